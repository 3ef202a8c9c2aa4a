#!/bin/sh
# Reproduces docs/study.md: the paper's Figures 8-11 (plus the stiffness ratio of contact and
# bond together, and the contact modulus alone) as `dem-cli sweep` runs of sandstone-10,
# triaxial at 2 MPa, default strain rate, on coarse specimens (Rmin 1.0 mm, about 1,200
# disks) packed here with seeds 1, 2, 3. Seed 1 runs every value; seeds 2 and 3 the two end
# values (packing scatter). A sweep already done in WORK is kept, an interrupted one resumed.
#
#   sh docs/study/run.sh [WORK]      # WORK: scratch folder, default /tmp/dem-study
#
# Specimens and run folders go to WORK, never into the repository; the plots of seed 1 are
# copied to docs/study/. 53 runs and 3 packings: about 15 minutes of one core (894 s user
# time measured, docs/study.md). DEM=path/to/dem-cli skips the build.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
work=${1:-/tmp/dem-study}
if [ -z "${DEM:-}" ]; then
    cargo build --release -p dem-cli --manifest-path "$root/Cargo.toml"
    DEM="$root/target/release/dem-cli"
fi
mkdir -p "$work"
run() { nice -n 5 "$DEM" "$@" --threads 1; }

for s in 1 2 3; do
    [ -f "$work/spec-$s.txt" ] || run pack --rmin 1.0 --seed "$s" --out "$work/spec-$s.txt"
done

# name  all values (seed 1)  end values (seeds 2, 3)
sweeps="kratio 0.5,0.75,1,1.25,1.5 0.5,1.5
pb_fa 10,20,30,40,50 10,50
fric 0.15,0.225,0.3,0.375,0.45 0.15,0.45
emod+pb_emod 500,750,1000,1250,1500 500,1500
emod 500,750,1000,1250,1500 500,1500
kratio+pb_kratio 0.5,0.75,1,1.25,1.5 0.5,1.5"

echo "$sweeps" | while read -r name all ends; do
    for s in 1 2 3; do
        vals=$ends
        [ "$s" = 1 ] && vals=$all
        out="$work/$name-s$s"
        if [ ! -f "$out/sweep.csv" ] || grep -q '"complete": false' "$out/sweep.json" 2>/dev/null; then
            if [ -f "$out/checkpoint.bin" ]; then
                nice -n 5 "$DEM" resume "$out"
            else
                rm -rf "$out"
                run sweep --param "$name=$vals" --confining 2 --material sandstone-10 \
                    --specimen "$work/spec-$s.txt" --seed "$s" --out "$out"
            fi
        fi
    done
    cp "$work/$name-s1/overlay.svg" "$here/$name-overlay.svg"
    cp "$work/$name-s1/trend.svg" "$here/$name-trend.svg"
done

# The tables of docs/study.md: every value of seed 1, and the end-to-end change per seed.
python3 "$here/tables.py" "$work"
