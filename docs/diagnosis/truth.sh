#!/bin/sh
# The truth check of docs/diagnosis.md: the error of the model that made each hidden-effect
# campaign (the preset with the true effect at its true value, from truth.toml), run the way
# diagnose runs every model (its replica specimens, seeds 1 to 4), against the campaign. No
# fit can be trusted to beat this by much: what is left is the scatter between the campaign's
# packings and diagnose's. Each diagnosis starts from the true model and stops once it has
# scored it (`--stop-after start`: 3 model runs, a few seconds per campaign).
#   sh docs/diagnosis/truth.sh DIR      (DIR/campaigns/*.csv and truth.toml, as matrix.sh makes)
# DIAGNOSE_FLAGS adds flags to every run (the same as the diagnoses being checked); RMIN sets
# the resolution, mm (default 2.0, the campaigns' own; pass --replicas 4 in DIAGNOSE_FLAGS
# for finer ones, where diagnose's default is fewer replicas).
set -eu
dir=$1
. "$(dirname "$0")/setup.sh"
python3 - "$dir/campaigns/truth.toml" <<'EOF' > "$work/list"
import sys, tomllib
for c in tomllib.load(open(sys.argv[1], "rb"))["campaign"]:
    print(c["file"], c["effect"], c["value"])
EOF
while read -r file effect value; do
    [ -f "$dir/campaigns/$file" ] || continue
    flag=""
    [ "$effect" = none ] || flag="--effect $effect=$value"
    log="$work/$file.log"
    # shellcheck disable=SC2086
    "$bin" diagnose --measured "$dir/campaigns/$file" $flag --stop-after start \
        ${DIAGNOSE_FLAGS:-} --rmin "${RMIN:-2.0}" --strain-rate 0.5 --threads 2 \
        --out "$work/$file.out" > /dev/null 2> "$log" || true
    echo "$file $effect=$value $(grep '^start model' "$log" || echo 'no error printed')"
done < "$work/list"
