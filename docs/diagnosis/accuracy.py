#!/usr/bin/env python3
"""The accuracy matrix of docs/diagnosis.md: diagnose on campaigns that are not the preset.

Each packing seed S gives one campaign per effect (and one without), made by
fixtures/hidden-effect/make.py --shift: base parameters shifted (emod, pb_ten, pb_coh by up to
20 %, fric by up to 0.1), the effect's strength drawn in 0.25 to 1 x its useful maximum, three
triaxial tests (1, 2, 4 MPa) to --max-strain, each the mean of the packings S to S+3 (none of
which diagnose uses: its replicas are seeds 1 to 4), with the fixtures' measurement noise.

Resumable: every campaign's diagnose.json is kept in OUT/results/NAME.json as it finishes, and
a rerun skips what is there, so a long matrix can be stopped and continued. Two diagnoses run
at a time, one thread each (--jobs). The table is written to OUT/accuracy.md each time a
result comes in, with what is still missing said.

    python3 docs/diagnosis/accuracy.py                       # the scored set
    python3 docs/diagnosis/accuracy.py --table-only           # tabulate what is there
    python3 docs/diagnosis/accuracy.py --seeds 901 --out /tmp/dem-tuning   # a tuning set
    python3 docs/diagnosis/accuracy.py --effects none,rate_strength --confining 1,2,4,2@2 \
        --out /tmp/dem-rate                                   # campaigns at two rates

Standard library only.
"""

import argparse
import concurrent.futures as cf
import json
import math
import os
import re
import subprocess
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
EFFECTS = ["none", "softening", "rolling", "dilation", "partial_bonding", "strength_scatter"]
# Scored seeds: each campaign averages packings S to S+3, so seeds 10 apart share none. The
# tuning campaigns (seeds 901...) are never scored.
SCORED = [1001, 1011, 1021, 1031, 1041, 1051]


def wilson(k, n, z=1.96):
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def share(k, n):
    lo, hi = wilson(k, n)
    return f"{k}/{n} = {100 * k / max(n, 1):.0f} % (95 %: {100 * lo:.0f}-{100 * hi:.0f} %)"


def run_diagnose(bin_, out, measured, result, extra):
    """`dem-cli diagnose --json` on `measured`, one thread, in OUT/runs/NAME (NAME from
    `result`, its log beside it); the JSON kept in `result` (atomically) and returned, or None
    when the run failed. A result already there is read, not run again."""
    if os.path.exists(result):
        with open(result) as f:
            return json.load(f)
    name = os.path.basename(result)[:-5]
    run = os.path.join(out, "runs", name)
    subprocess.run(["rm", "-rf", run], check=True)
    cmd = [bin_, "diagnose", "--measured", measured, "--threads", "1", "--out", run,
           "--json"] + extra
    with open(run + ".log", "w") as log:
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=log, text=True)
    if r.returncode != 0:
        print(f"{name}: diagnose failed ({r.returncode}), see {run}.log", file=sys.stderr)
        return None
    tmp = result + ".tmp"
    with open(tmp, "w") as f:
        f.write(r.stdout)
    os.replace(tmp, result)
    return json.loads(r.stdout)


def write_table(lines, out, name):
    """Writes the table to OUT/NAME atomically (a reader never sees half of it); returns it."""
    text = "\n".join(lines) + "\n"
    tmp = os.path.join(out, f".{name}.tmp")
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, os.path.join(out, name))
    return text


def read_truth(path):
    """truth.toml's [[campaign]] blocks, as dicts (the few keys make.py writes)."""
    out, cur = [], None
    for line in open(path):
        line = line.strip()
        if line == "[[campaign]]":
            cur = {}
            out.append(cur)
        elif cur is not None and "=" in line:
            k, v = (x.strip() for x in line.split("=", 1))
            cur[k] = json.loads(v) if not v.startswith('"') else v.strip('"')
    return out


def make(args, seed):
    folder = os.path.join(args.out, "campaigns", f"s{seed}")
    truth = os.path.join(folder, "truth.toml")
    if not os.path.exists(truth):
        cmd = [sys.executable, os.path.join(ROOT, "fixtures/hidden-effect/make.py"), "--shift",
               "--seeds", str(seed), "--effects", ",".join(args.effects), "--rmin", args.rmin,
               "--max-strain", args.max_strain, "--confining", args.confining, "--out", folder,
               "--bin", args.bin]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    return [(os.path.join(folder, c["file"]), c) for c in read_truth(truth)]


def diagnose(args, path, lock):
    name = os.path.basename(path)[:-4]
    result = os.path.join(args.out, "results", name + ".json")
    if os.path.exists(result):
        return name
    if run_diagnose(args.bin, args.out, path, result, ["--rmin", args.rmin, "--strain-rate",
                                                      "0.5"] + args.flags.split()) is None:
        return name
    with lock:
        print(f"{name} done", file=sys.stderr)
        table(args)
    return name


def table(args):
    rows, missing = [], []
    for seed in args.seeds:
        truth = os.path.join(args.out, "campaigns", f"s{seed}", "truth.toml")
        if not os.path.exists(truth):
            missing += [f"{e}-s{seed}" for e in args.effects]
            continue
        for c in read_truth(truth):
            name = c["file"][:-4]
            res = os.path.join(args.out, "results", name + ".json")
            if not os.path.exists(res):
                missing.append(name)
                continue
            d = json.load(open(res))
            rows.append((name, c, d))
    # A decision may name an effect outside --effects (a rate campaign decided `rolling`):
    # it gets a column too, or the matrix would drop it.
    named = [e for e in args.effects if e != "none"]
    for _, _, d in rows:
        r = d["recommended"]
        if d["decision"] == "effect" and r and r not in named:
            named.append(r)
    cols = ["none"] + named + ["undecided"]
    m = {t: {c: 0 for c in cols} for t in args.effects}
    lines = [f"# diagnose accuracy ({len(rows)} campaigns; flags: {args.flags or '(defaults)'})",
             "", "| true \\ decided | " + " | ".join(cols) + " |",
             "|---" * (len(cols) + 1) + "|"]
    named = wrong = inset = n = 0
    alarms = nones = 0
    sizes = []
    per = []
    for name, c, d in rows:
        t = c["effect"]
        dec = d["decision"]
        col = "undecided" if dec == "undecided" else (d["recommended"] or "none")
        m[t][col] = m[t].get(col, 0) + 1
        n += 1
        ok = (t == "none" and dec == "none") or (dec == "effect" and d["recommended"] == t)
        named += ok
        det = d["detectable_strength"].get(t) if t != "none" else None
        if dec == "effect" and d["recommended"] != t:
            wrong += 1
        elif dec == "none" and t != "none" and det is not None and c["value"] >= det:
            wrong += 1
        nr = d["not_ruled_out"]
        inset += t in nr
        sizes.append(len(nr))
        if t == "none":
            nones += 1
            alarms += dec != "none"
        per.append(f"| {name} | {t} | {c['value']} | {dec} | {d['recommended'] or '-'} | "
                   f"{', '.join(nr)} | {det if det is not None else '-'} | "
                   f"{'yes' if d.get('unexplained') else 'no'} |")
    for t in args.effects:
        lines.append(f"| {t} | " + " | ".join(str(m[t][c]) if m[t][c] else "." for c in cols) + " |")
    sizes.sort()
    med = sizes[len(sizes) // 2] if sizes else 0
    if sizes and len(sizes) % 2 == 0:
        med = (sizes[len(sizes) // 2 - 1] + sizes[len(sizes) // 2]) / 2
    lines += ["", f"- decision names the truth: {share(named, n)}",
              f"- wrong decision (another effect recommended, or none where the truth is above the "
              f"detectable strength the campaign reports): {share(wrong, n)}",
              f"- truth in not_ruled_out: {share(inset, n)}; median set size {med}",
              f"- false alarms on the campaigns without an effect: {share(alarms, nones)}", "",
              "| campaign | truth | strength | decision | recommended | not ruled out | "
              "detectable strength of the truth | unexplained |", "|---|---|---|---|---|---|---|---|"]
    lines += per
    if missing:
        lines += ["", f"missing ({len(missing)}): " + ", ".join(missing)]
    return write_table(lines, args.out, "accuracy.md")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", default="/tmp/dem-accuracy")
    p.add_argument("--seeds", default=",".join(map(str, SCORED)))
    p.add_argument("--effects", default=",".join(EFFECTS))
    p.add_argument("--rmin", default="2.0")
    p.add_argument("--max-strain", default="0.016")
    p.add_argument("--confining", default="1,2,4",
                   help="make.py's --confining: the tests, MPa[@RATE], comma-separated")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--flags", default="", help="extra diagnose flags, one string")
    p.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "dem-cli"))
    p.add_argument("--table-only", action="store_true")
    a = p.parse_args()
    a.seeds = [int(s) for s in a.seeds.split(",")]
    a.effects = a.effects.split(",")
    for e in a.effects:
        if not re.fullmatch(r"[a-z_]+", e):
            sys.exit(f"--effects: {e!r} is not an effect name")
    os.makedirs(os.path.join(a.out, "results"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "runs"), exist_ok=True)
    if a.table_only:
        print(table(a), end="")
        return
    lock = threading.Lock()
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = []
        for seed in a.seeds:
            for path, _ in make(a, seed):
                futures.append(pool.submit(diagnose, a, path, lock))
        for f in futures:
            f.result()
    print(table(a), end="")


if __name__ == "__main__":
    main()
