#!/bin/sh
# The other half of the truth check of docs/diagnosis.md: the calibrated baseline's error on
# all tests of each campaign, from a diagnosis stopped once the baseline is calibrated
# (`--stop-after baseline`; it prints `baseline calibrated: error A -> B`, B the figure). Two
# campaigns at a time, one thread each; about 4 min per campaign per core at Rmin 2.0 with
# five tests, 6 min at Rmin 1.4.
#   sh docs/diagnosis/baseline.sh DIR      (DIR/campaigns/*.csv, as make.py writes them)
# DIAGNOSE_FLAGS and RMIN as in truth.sh.
set -eu
dir=$1
. "$(dirname "$0")/setup.sh"
# Two campaigns at a time, each in a background subshell.
n=0
for f in "$dir"/campaigns/*.csv; do
    (
        name=$(basename "$f" .csv)
        log="$work/$name.log"
        # shellcheck disable=SC2086
        "$bin" diagnose --measured "$f" --stop-after baseline \
            ${DIAGNOSE_FLAGS:-} --rmin "${RMIN:-2.0}" --strain-rate 0.5 --threads 1 \
            --out "$work/$name.out" > /dev/null 2> "$log" || true
        echo "$name $(grep "^baseline calibrated" "$log" || echo "no baseline printed")"
    ) &
    n=$((n + 1))
    [ $((n % 2)) -ne 0 ] || wait
done
wait
