#!/bin/sh
# The other half of the truth check of docs/diagnosis.md: the calibrated baseline's error on
# all tests of each campaign, from a diagnosis stopped once it has printed
# `baseline calibrated: error A -> B` (B is the figure). Two campaigns at a time, one thread
# each; about 4 min per campaign per core at Rmin 2.0 with five tests, 6 min at Rmin 1.4.
#   sh docs/diagnosis/baseline.sh DIR      (DIR/campaigns/*.csv, as make.py writes them)
# DIAGNOSE_FLAGS and RMIN as in truth.sh.
set -eu
dir=$1
. "$(dirname "$0")/setup.sh"
export bin work DIAGNOSE_FLAGS="${DIAGNOSE_FLAGS:-}" RMIN="${RMIN:-2.0}"
ls "$dir"/campaigns/*.csv | xargs -P 2 -I{} sh -c '
    name=$(basename "{}" .csv)
    log="$work/$name.log"
    : > "$log"
    "$bin" diagnose --measured "{}" $DIAGNOSE_FLAGS --rmin "$RMIN" --strain-rate 0.5 \
        --threads 1 --out "$work/$name.out" 2>> "$log" &
    pid=$!
    while kill -0 "$pid" 2> /dev/null && ! grep -q "^baseline calibrated" "$log"; do sleep 1; done
    kill "$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
    echo "$name $(grep "^baseline calibrated" "$log" || echo "no baseline printed")"'
