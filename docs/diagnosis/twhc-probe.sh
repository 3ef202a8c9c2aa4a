#!/bin/sh
# The TWHC probe of docs/diagnosis.md: would a hollow-cylinder test tell softening apart from
# the baseline that absorbs it in triaxial tests? Calibrates the baseline on the softening
# fixture (diagnose --stop-after baseline), then runs `twhc` at Rmin 1.0 mm with the true
# model (the preset with softening = 4) and with the baseline on four packings (seeds 1-4),
# two at a time, and prints each run's failure pressure (MPa; "none" if the hole held to 50
# MPa). About 9 minutes on 2 cores.   sh docs/diagnosis/twhc-probe.sh
set -eu
. "$(dirname "$0")/setup.sh"
"$bin" diagnose --measured "$root/fixtures/hidden-effect/softening-pack101.csv" --rmin 2.0 \
    --strain-rate 0.5 --threads 2 --stop-after baseline --out "$work/base" > /dev/null 2> "$work/base.log"
grep '^baseline calibrated' "$work/base.log"
for s in 1 2 3 4; do
    "$bin" twhc --rmin 1.0 --seed "$s" --threads 1 --json --effect softening=4 \
        --out "$work/true-$s" > "$work/true-$s.json" 2> /dev/null &
    "$bin" twhc --rmin 1.0 --seed "$s" --threads 1 --json --model "$work/base/baseline.toml" \
        --out "$work/base-$s" > "$work/base-$s.json" 2> /dev/null &
    wait
done
echo "seed true_model_failure_mpa baseline_failure_mpa"
for s in 1 2 3 4; do
    python3 - "$work/true-$s.json" "$work/base-$s.json" "$s" <<'PY'
import json, sys
f = [json.load(open(p)).get("failure_pressure_mpa") for p in sys.argv[1:3]]
print(sys.argv[3], *("none" if v is None else f"{v:.2f}" for v in f))
PY
done
