#!/usr/bin/env python3
"""The loop of docs/diagnosis.md, "The next test": diagnose, run the test it asks for,
diagnose again; and, paired on the same campaigns, the same with a test drawn at random from
the same grid.

For each campaign of the accuracy matrix (docs/diagnosis/accuracy.py's campaigns folder, made
by fixtures/hidden-effect/make.py --shift):
1. diagnose it at the defaults (the next test looked for) -> OUT/first/NAME.json;
2. if it asks for a test: make that test from the campaign's truth (make.py
   --from-diagnosis) and, for the pairing, one other grid test drawn with a seed from the
   campaign's name (make.py --choice N);
3. diagnose both extended campaigns (--no-next-test) -> OUT/after/NAME-asked.json and
   NAME-random.json.
The table (OUT/next_test.md) gives the decisions before and after, the share naming the truth
with its 95 % interval, the paired wins of the asked test over the random one, and the
predicted against the achieved separation of the pairs the asked test was chosen for.

Resumable: every result is kept as it finishes and a rerun skips what is there.

    python3 docs/diagnosis/next_test.py --acc /tmp/acc --out /tmp/dem-next
    python3 docs/diagnosis/next_test.py --acc /tmp/acc --out /tmp/dem-next --table-only

Standard library only.
"""

import argparse
import concurrent.futures as cf
import json
import math
import os
import random
import subprocess
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import accuracy  # noqa: E402
from accuracy import EFFECTS, SCORED, read_truth, share, write_table  # noqa: E402


def run_diagnose(args, measured, out_json, extra):
    return accuracy.run_diagnose(args.bin, args.out, measured, out_json,
                                 ["--rmin", args.rmin] + extra)


def extend(args, campaign, first_json, choice, out_csv):
    if os.path.exists(out_csv):
        return True
    cmd = [sys.executable, os.path.join(ROOT, "fixtures/hidden-effect/make.py"), "--bin",
           args.bin, "--campaign", campaign, "--from-diagnosis", first_json, "--choice",
           str(choice), "--out", out_csv]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        print(f"{out_csv}: make.py failed: {r.stderr.strip()}", file=sys.stderr)
        return False
    return True


def random_choice(name, first):
    """A grid test other than the asked one, drawn with a seed from the campaign's name."""
    nt = first["next_test"]
    others = [i for i, t in enumerate(nt["grid"]) if t["test"] != nt["test"]]
    return random.Random(f"random-{name}").choice(others) if others else None


def one(args, campaign, lock):
    name = os.path.basename(campaign)[:-4]
    first_json = os.path.join(args.out, "first", name + ".json")
    first = run_diagnose(args, campaign, first_json, [])
    if first is None or not first.get("next_test"):
        return
    for label, choice in (("asked", "best"), ("random", random_choice(name, first))):
        if choice is None:
            continue
        ext = os.path.join(args.out, "campaigns", f"{name}-{label}.csv")
        if extend(args, campaign, first_json, choice, ext):
            run_diagnose(args, ext, os.path.join(args.out, "after", f"{name}-{label}.json"),
                         ["--no-next-test"])
    with lock:
        print(f"{name} done", file=sys.stderr)
        table(args)


def named(truth, d):
    if d is None:
        return None
    if truth == "none":
        return d["decision"] == "none"
    return d["decision"] == "effect" and d["recommended"] == truth


def gap(d, truth, other):
    """χ² of `other` minus the truth's, in diagnosis d (its evidence; none is the baseline)."""
    def chi2(x):
        return d["baseline"]["chi2"] if x == "none" else d["evidence"][x]["chi2"]
    return chi2(other) - chi2(truth)


def margin(d, truth):
    """The truth's smallest χ² gap to another candidate (none included): above 0 the truth fits
    best, above 3.84 every other candidate is ruled out. A finer measure than the decision of
    whether a test moved the evidence toward the truth."""
    return min(gap(d, truth, x) for x in ["none"] + list(d["evidence"]) if x != truth)


def campaigns(args):
    out = []
    for seed in args.seeds:
        folder = os.path.join(args.acc, "campaigns", f"s{seed}")
        truth = os.path.join(folder, "truth.toml")
        if not os.path.exists(truth):
            continue
        for c in read_truth(truth):
            if c["effect"] in args.effects:
                out.append((os.path.join(folder, c["file"]), c))
    return out


def load(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def table(args):
    rows, missing = [], []
    n = before = after = rand = asked_n = 0
    wins = losses = ties = 0
    pred_ach = []
    margins = []
    for path, c in campaigns(args):
        name = os.path.basename(path)[:-4]
        t = c["effect"]
        first = load(os.path.join(args.out, "first", name + ".json"))
        if first is None:
            missing.append(name)
            continue
        nt = first.get("next_test")
        a = load(os.path.join(args.out, "after", f"{name}-asked.json"))
        r = load(os.path.join(args.out, "after", f"{name}-random.json"))
        if nt and a is None:
            missing.append(name)
            continue
        if nt and r is None:
            # The asked arm alone: shown, not counted (the figures below are paired).
            missing.append(name + " (random arm)")
            rows.append(f"| {name} | {t} | {c['value']} | {first['decision']} "
                        f"{first['recommended'] or ''} | {nt['test']} | {a['decision']} "
                        f"{a['recommended'] or ''} | "
                        f"{nt['grid'][random_choice(name, first)]['test']} | (not run yet) |")
            continue
        n += 1
        b0 = named(t, first)
        before += b0
        # Without a next test asked, the decision stands as it was.
        a0 = named(t, a) if nt else b0
        r0 = named(t, r) if nt else b0
        after += a0
        rand += r0
        if nt:
            asked_n += 1
            wins += a0 and not r0
            losses += r0 and not a0
            ties += a0 == r0
            if t != "none":
                margins.append((name, margin(first, t), margin(a, t), margin(r, t)))
            for p in nt["pairs"]:
                if p["truth"] == t:
                    pred_ach.append((name, p["taken_for"], p["chi2"], gap(a, t, p["taken_for"])))
        rows.append(
            f"| {name} | {t} | {c['value']} | {first['decision']} "
            f"{first['recommended'] or ''} | {nt['test'] if nt else '-'} | "
            f"{(a['decision'] + ' ' + (a['recommended'] or '')) if nt else '-'} | "
            f"{(nt['grid'][random_choice(name, first)]['test'] if nt else '-')} | "
            f"{(r['decision'] + ' ' + (r['recommended'] or '')) if nt else '-'} |")
    lines = ["# The next test: decisions before and after the asked test, and a random one",
             "", f"Campaigns: {args.acc}/campaigns (seeds {', '.join(map(str, args.seeds))}); "
             f"Rmin {args.rmin} mm; diagnose at its defaults.", "",
             f"- decision names the truth before: {share(before, n)}",
             f"- after the asked test: {share(after, n)}",
             f"- after a random test of the same grid instead: {share(rand, n)}",
             f"- campaigns that asked for a test: {asked_n} of {n}; asked named the truth and "
             f"random did not: {wins}; the reverse: {losses}; same outcome: {ties}"]
    if pred_ach:
        within = sum(1 for *_, p, q in pred_ach if abs(q - p) <= 2 * math.sqrt(max(p, 0)) + 2)
        ratios = sorted(q / p for *_, p, q in pred_ach if p > 0)
        ratio = (f"median {ratios[len(ratios) // 2]:.2f} (range {ratios[0]:.2f} to "
                 f"{ratios[-1]:.2f})" if ratios else "none (no predicted gap above 0)")
        right = sum(1 for *_, p, q in pred_ach if q > 0)
        apart = sum(1 for *_, p, q in pred_ach if q > 3.84)
        lines += [f"- predicted against achieved gap, truth's pairs of the asked test: "
                  f"{within} of {len(pred_ach)} within 2 sqrt(predicted) + 2 (the noise of a "
                  f"chi-square gap of one degree of freedom); achieved / predicted: {ratio}; "
                  f"the truth fits better after the test in {right} of {len(pred_ach)}, by more "
                  f"than 3.84 (the other one ruled out) in {apart}"]
    if margins:
        better = sum(1 for _, _, a, r in margins if a > r)
        lines += [f"- the truth's margin (its smallest χ² gap to another candidate) after the "
                  f"asked test against after the random one, campaigns with an effect: larger "
                  f"in {better} of {len(margins)} (before / asked / random: "
                  + "; ".join(f"{n} {b:.1f} / {a:.1f} / {r:.1f}" for n, b, a, r in margins)
                  + ")"]
    lines += ["", "| campaign | truth | strength | before | asked test | after it | random test "
              "| after it |", "|---|---|---|---|---|---|---|---|"] + rows
    if pred_ach:
        lines += ["", "| campaign | taken for | predicted gap | achieved gap |", "|---|---|---|---|"]
        lines += [f"| {a} | {b} | {p:.1f} | {q:.1f} |" for a, b, p, q in pred_ach]
    if missing:
        lines += ["", f"missing ({len(missing)}): " + ", ".join(missing)]
    return write_table(lines, args.out, "next_test.md")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--acc", default="/tmp/dem-accuracy", help="accuracy.py's --out")
    p.add_argument("--out", default="/tmp/dem-next")
    p.add_argument("--seeds", default=",".join(map(str, SCORED)))
    p.add_argument("--effects", default=",".join(EFFECTS))
    p.add_argument("--rmin", default="2.0")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "dem-cli"))
    p.add_argument("--table-only", action="store_true")
    a = p.parse_args()
    a.seeds = [int(s) for s in a.seeds.split(",")]
    a.effects = a.effects.split(",")
    for d in ("first", "after", "runs", "campaigns"):
        os.makedirs(os.path.join(a.out, d), exist_ok=True)
    if a.table_only:
        print(table(a), end="")
        return
    lock = threading.Lock()
    with cf.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for f in [pool.submit(one, a, path, lock) for path, _ in campaigns(a)]:
            f.result()
    print(table(a), end="")


if __name__ == "__main__":
    main()
