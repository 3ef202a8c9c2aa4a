#!/usr/bin/env python3
"""Paired checks of the adaptive loading against the fixed quasi-static rate (issue 26, item 1).

Each case is run twice on the same specimen: `--loading adaptive` (no rate, so the adaptive
driver picks its own speed over the quasi-static 0.125 /s) and `--strain-rate RATE` (a fixed
rate). The paired differences (adaptive - fixed, % of fixed) of peak q and E are summarised by
their mean and a 95 % t interval; steps and wall seconds by the ratio of sums.

Resumable: every run's summary.json is kept under OUT/runs/, and a case already there is not
run again. Runs go one at a time under `nice -n 10` on one thread (the machine is shared).

    python3 benches/adaptive_loading.py --bin target/release/dem-cli --out /tmp/adaptive-checks
    python3 benches/adaptive_loading.py --out /tmp/adaptive-checks --table-only

The table is written to OUT/table.md after every finished pair.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

PRESETS = ["sandstone-10", "sandstone-12", "sandstone-14"]
CONFINING = [0, 1, 2, 4]  # MPa; 0 is the UCS (`uniaxial`)
# The effects checked, each on sandstone-10 at 2 MPa: the two the issue names, and
# rate_strength, the effect that reads the loading rate.
EFFECTS = ["rolling=0.1", "softening=2", "rate_strength=0.1"]

# Two-sided 95 % Student t quantiles by degrees of freedom.
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
       9: 2.262, 10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042}


def t95(df):
    keys = sorted(k for k in T95 if k <= df)
    return T95[keys[-1]] if keys else float("nan")


def cases(seeds):
    # sandstone-10 first, then the effects on it, then the other presets: a campaign cut short
    # has every kind of check for one preset.
    for preset in PRESETS:
        for c in CONFINING:
            for s in seeds:
                yield (f"{preset}-{c}MPa", preset, c, None, s)
        if preset == PRESETS[0]:
            for e in EFFECTS:
                for s in seeds:
                    yield (f"sandstone-10-2MPa-{e}", "sandstone-10", 2, e, s)


def run(args, name, preset, confining, effect, seed, loading):
    runs = os.path.join(args.out, "runs")
    os.makedirs(runs, exist_ok=True)
    tag = f"{name}-seed{seed}-{loading}"
    keep = os.path.join(runs, tag + ".json")
    if os.path.exists(keep):
        with open(keep) as f:
            return json.load(f)
    spec = os.path.join(args.out, "specimens", f"rmin{args.rmin}-seed{seed}.txt")
    if not os.path.exists(spec):
        os.makedirs(os.path.dirname(spec), exist_ok=True)
        subprocess.run(["nice", "-n", "10", args.bin, "pack", "--rmin", str(args.rmin),
                        "--seed", str(seed), "--threads", "1", "--out", spec + ".tmp"],
                       check=True, stdout=subprocess.DEVNULL)
        os.replace(spec + ".tmp", spec)
    cmd = ["nice", "-n", "10", args.bin]
    cmd += ["uniaxial"] if confining == 0 else ["triaxial", "--confining", str(confining)]
    cmd += ["--specimen", spec, "--material", preset, "--seed", str(seed), "--threads", "1",
            "--stop-at-peak", "--json", "--checkpoint-every", "0",
            "--out", os.path.join(args.out, "work", tag)]
    if effect:
        cmd += ["--effect", effect]
    cmd += ["--loading", "adaptive"] if loading == "adaptive" else ["--strain-rate", str(args.rate)]
    subprocess.run(["rm", "-rf", os.path.join(args.out, "work", tag)], check=True)
    t0 = time.time()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    d["measured_wall_seconds"] = time.time() - t0
    with open(keep + ".tmp", "w") as f:
        json.dump(d, f)
    os.replace(keep + ".tmp", keep)
    subprocess.run(["rm", "-rf", os.path.join(args.out, "work", tag)], check=True)
    return d


def interval(xs):
    n = len(xs)
    m = statistics.fmean(xs)
    if n < 2:
        return m, float("nan")
    return m, t95(n - 1) * statistics.stdev(xs) / math.sqrt(n)


def table(args, seeds):
    groups = {}
    for name, preset, c, e, s in cases(seeds):
        runs = os.path.join(args.out, "runs")
        pa = os.path.join(runs, f"{name}-seed{s}-adaptive.json")
        pf = os.path.join(runs, f"{name}-seed{s}-fixed.json")
        if not (os.path.exists(pa) and os.path.exists(pf)):
            continue
        a, f = json.load(open(pa)), json.load(open(pf))
        groups.setdefault(name, []).append((a, f))
    rows = ["| case | n | peak q, fixed (MPa) | peak q diff (%) [95 % CI] | E diff (%) [95 % CI] "
            "| strain at peak diff (%) | steps adaptive / fixed | wall adaptive / fixed |",
            "|---|---|---|---|---|---|---|---|"]
    allp, alle, sa, sf, wa, wf = [], [], 0, 0, 0.0, 0.0
    for name, pairs in groups.items():
        dp = [100 * (a["peak_deviatoric_mpa"] / f["peak_deviatoric_mpa"] - 1) for a, f in pairs]
        de = [100 * (a["youngs_modulus_mpa"] / f["youngs_modulus_mpa"] - 1) for a, f in pairs]
        ds = [100 * (a["axial_strain_at_peak"] / f["axial_strain_at_peak"] - 1) for a, f in pairs]
        steps = sum(a["steps"] for a, _ in pairs) / sum(f["steps"] for _, f in pairs)
        wall = (sum(a["measured_wall_seconds"] for a, _ in pairs)
                / sum(f["measured_wall_seconds"] for _, f in pairs))
        mp, hp = interval(dp)
        me, he = interval(de)
        ms, hs = interval(ds)
        qf = statistics.fmean(f["peak_deviatoric_mpa"] for _, f in pairs)
        rows.append(f"| {name} | {len(pairs)} | {qf:.3f} | {mp:+.2f} [{mp - hp:+.2f}, {mp + hp:+.2f}] "
                    f"| {me:+.2f} [{me - he:+.2f}, {me + he:+.2f}] | {ms:+.1f} +/- {hs:.1f} "
                    f"| {steps:.3f} | {wall:.3f} |")
        allp += dp
        alle += de
        sa += sum(a["steps"] for a, _ in pairs)
        sf += sum(f["steps"] for _, f in pairs)
        wa += sum(a["measured_wall_seconds"] for a, _ in pairs)
        wf += sum(f["measured_wall_seconds"] for _, f in pairs)
    if allp:
        mp, hp = interval(allp)
        me, he = interval(alle)
        rows.append(f"| all | {len(allp)} | | {mp:+.2f} [{mp - hp:+.2f}, {mp + hp:+.2f}] "
                    f"| {me:+.2f} [{me - he:+.2f}, {me + he:+.2f}] | | {sa / sf:.3f} | {wa / wf:.3f} |")
    text = "\n".join(rows) + "\n"
    with open(os.path.join(args.out, "table.md.tmp"), "w") as f:
        f.write(text)
    os.replace(os.path.join(args.out, "table.md.tmp"), os.path.join(args.out, "table.md"))
    return text


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default="target/release/dem-cli")
    p.add_argument("--out", required=True)
    p.add_argument("--rmin", default="1.0")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--rate", default="0.125", help="the fixed run's strain rate, 1/s")
    p.add_argument("--only", default="", help="run only cases whose name contains this")
    p.add_argument("--table-only", action="store_true")
    args = p.parse_args()
    seeds = list(range(1, args.seeds + 1))
    if not args.table_only:
        for name, preset, c, e, s in cases(seeds):
            if args.only and args.only not in name:
                continue
            for loading in ("adaptive", "fixed"):
                run(args, name, preset, c, e, s, loading)
            table(args, seeds)
            print(f"done {name} seed {s}", file=sys.stderr, flush=True)
    sys.stdout.write(table(args, seeds))


if __name__ == "__main__":
    main()
