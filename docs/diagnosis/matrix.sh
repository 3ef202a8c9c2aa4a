#!/bin/sh
# The confusion matrix of docs/diagnosis.md: hidden-effect campaigns on three sets of packing
# seeds, one diagnosis each (two at a time, one thread each, each packing its own four
# replica specimens, seeds 1 to 4), tabulated by matrix.py. About 7 minutes per campaign per
# core; 21 campaigns take about 75 minutes on 2 cores (65 with one refit step, 2026-12-16).
# SETS=101 runs one packing set only;
# DIAGNOSE_FLAGS adds flags to every diagnosis (for example --candidates ...).
#   sh docs/diagnosis/matrix.sh [OUT]        (default OUT: /tmp/dem-diagnosis-matrix)
set -eu
out=${1:-/tmp/dem-diagnosis-matrix}
. "$(dirname "$0")/setup.sh"
mkdir -p "$out/results" "$out/runs"
# Set S averages packings S to S+3, so sets 10 apart share none.
[ -f "$out/campaigns/truth.toml" ] ||
    python3 "$root/fixtures/hidden-effect/make.py" --seeds 101,111,121 --out "$out/campaigns"
DIAGNOSE_FLAGS=${DIAGNOSE_FLAGS:-}
export bin out DIAGNOSE_FLAGS
sets=${SETS:-101,111,121}
for s in $(echo "$sets" | tr , ' '); do ls "$out"/campaigns/*-pack"$s".csv; done | xargs -P 2 -I{} sh -c '
    name=$(basename "{}" .csv)
    [ -s "$out/results/$name.json" ] && exit 0
    rm -rf "$out/runs/$name"
    "$bin" diagnose --measured "{}" --rmin 2.0 --strain-rate 0.5 $DIAGNOSE_FLAGS \
        --threads 1 --out "$out/runs/$name" --json > "$out/results/$name.json.tmp" \
        2> "$out/runs/$name.log" &&
    mv "$out/results/$name.json.tmp" "$out/results/$name.json" && echo "$name done" >&2'
python3 "$root/docs/diagnosis/matrix.py" "$out"
