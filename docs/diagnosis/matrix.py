#!/usr/bin/env python3
"""Tabulates docs/diagnosis/matrix.sh's diagnoses against the truth file of their campaigns:
the confusion matrix (true effect against the top-ranked effect, `none` when no effect cuts
the held-out error by 20 % or more and in every fold, diagnose's rule), top-1 accuracy, and the median held-out reduction of
the top effect. Prints Markdown.   python3 docs/diagnosis/matrix.py OUT [--without E1,E2]

--without drops those effects from every ranking and their campaigns from the rows: exactly
what `dem-cli diagnose --candidates` without them gives, since each candidate's scan, refits
and folds depend only on the baseline and itself."""
import json
import os
import statistics
import sys
import tomllib

out = sys.argv[1]
without = []
if len(sys.argv) > 3 and sys.argv[2] == "--without":
    without = sys.argv[3].split(",")
with open(os.path.join(out, "campaigns", "truth.toml"), "rb") as f:
    truth = tomllib.load(f)["campaign"]
rows, cols = [], []
pairs = []
for c in truth:
    res = os.path.join(out, "results", c["file"].replace(".csv", ".json"))
    if not os.path.exists(res):
        continue
    with open(res) as f:
        d = json.load(f)
    if c["effect"] in without:
        continue
    ranking = [r for r in d["ranking"] if r["effect"] not in without]
    first = ranking[0]
    base_folds = d["baseline"]["fold_heldout_errors"]
    every = all(w < b for w, b in zip(first["fold_heldout_errors"], base_folds))
    top = first["effect"] if first["reduction"] >= 0.2 and every else "none"
    pairs.append((c["effect"], top, first["effect"], first["reduction"], c["file"],
                  d["baseline"]["heldout_error"], every))
names = [n for n in ["none", "softening", "rolling", "dilation", "partial_bonding",
                     "strength_scatter", "rate_strength"] if n not in without]
seen_true = [n for n in names if any(p[0] == n for p in pairs)]
print("| true \\ diagnosed | " + " | ".join(names) + " |")
print("|---" * (len(names) + 1) + "|")
for t in seen_true:
    cells = [str(sum(1 for p in pairs if p[0] == t and p[1] == n) or ".") for n in names]
    print(f"| {t} | " + " | ".join(cells) + " |")
right = sum(1 for p in pairs if p[0] == p[1])
print(f"\ntop-1 accuracy: {right}/{len(pairs)} = {100 * right / max(len(pairs), 1):.0f} %")
effects = [p for p in pairs if p[0] != "none"]
if effects:
    right_e = sum(1 for p in effects if p[0] == p[1])
    print(f"over the hidden-effect campaigns alone: {right_e}/{len(effects)}")
    print("median held-out reduction of the top-ranked effect, hidden-effect campaigns: "
          f"{100 * statistics.median(p[3] for p in effects):.0f} %")
print("\n| campaign | true | ranked first | its reduction | in every fold | baseline held-out error |")
print("|---|---|---|---|---|---|")
for p in pairs:
    print(f"| {p[4]} | {p[0]} | {p[2]} | {100 * p[3]:.0f} % | {'yes' if p[6] else 'no'} | {p[5]:.4f} |")
ranked_right = sum(1 for p in effects if p[0] == p[2])
print(f"\ntrue effect ranked first (whether or not recommended): {ranked_right}/{len(effects)}")
