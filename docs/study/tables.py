"""The tables of docs/study.md from the sweep folders run.sh made (Python 3, standard library).

    python3 docs/study/tables.py [WORK] [NAME ...]

For each sweep NAME: seed 1's every value (peak q, E, strain at peak, Poisson's ratio, bonds
broken at the peak from curves.csv), then the end-to-end change of each seed and the seeds'
mean and spread (largest minus smallest change), the figures a trend is judged by.
"""
import csv
import os
import statistics
import sys
from collections import defaultdict

SWEEPS = ["kratio", "kratio+pb_kratio", "pb_fa", "fric", "emod+pb_emod", "emod"]


def rows(work, name, seed):
    f = f"{work}/{name}-s{seed}/sweep.csv"
    if not os.path.exists(f):
        return None
    with open(f) as fh:
        return list(csv.reader(fh))[1:]


def peak_breaks(work, name):
    """Bonds broken (tension, shear) at each value's peak, seed 1."""
    curves = defaultdict(list)
    with open(f"{work}/{name}-s1/curves.csv") as fh:
        for r in csv.DictReader(fh):
            curves[r["test"]].append(r)
    out = {}
    for test, pts in curves.items():
        q = [float(p["deviatoric_mpa"]) for p in pts]
        p = pts[max(range(len(q)), key=q.__getitem__)]
        out[test] = (p["broken_tension"], p["broken_shear"])
    return out


def table(work, name):
    first = rows(work, name, 1)
    if first is None:
        return
    breaks = peak_breaks(work, name)
    print(f"| `{name}` | peak q (MPa) | E (MPa) | axial strain at peak | Poisson's ratio | bonds broken at peak (tension / shear) |")
    print("|---|---|---|---|---|---|")
    for x in first:
        t, s = breaks[f"{name}={x[0]}"]
        print(f"| {x[0]} | {float(x[1]):.2f} | {float(x[3]):.0f} | {float(x[2]):.4f} | {float(x[4]):.3f} | {t} / {s} |")
    print()
    print(f"| end to end, {first[0][0]} -> {first[-1][0]} | peak q | E | strain at peak | Poisson's ratio |")
    print("|---|---|---|---|---|")
    changes = [[], [], []]
    for seed in (1, 2, 3):
        r = rows(work, name, seed)
        if r is None:
            continue
        a, b = r[0], r[-1]
        c = [100 * (float(b[i]) / float(a[i]) - 1) for i in (1, 3, 2)]
        for k in range(3):
            changes[k].append(c[k])
        print(
            f"| seed {seed} | {float(a[1]):.2f} -> {float(b[1]):.2f} MPa, {c[0]:+.1f} % "
            f"| {float(a[3]):.0f} -> {float(b[3]):.0f} MPa, {c[1]:+.1f} % "
            f"| {float(a[2]):.4f} -> {float(b[2]):.4f}, {c[2]:+.1f} % | {float(a[4]):.3f} -> {float(b[4]):.3f} |"
        )
    m = lambda v: f"{statistics.mean(v):+.1f} % (spread {max(v) - min(v):.1f})"
    print(f"| mean of the seeds (spread) | {m(changes[0])} | {m(changes[1])} | {m(changes[2])} | |")
    print()


if __name__ == "__main__":
    work = sys.argv[1] if len(sys.argv) > 1 else "/tmp/dem-study"
    for name in sys.argv[2:] or SWEEPS:
        print(f"### {name}\n")
        table(work, name)
