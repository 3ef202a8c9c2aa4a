#!/usr/bin/env python3
"""Do unload-reload cycles carry the effects a monotonic campaign hides? (docs/diagnosis.md,
"Unload-reload cycles").

For each campaign of a finished matrix (DIR/results/NAME.json from matrix.sh, with
DIR/campaigns/truth.toml), runs two models on diagnose's own four replica specimens (packed
with seeds 1 to 4, as diagnose packs them), at 1, 2 and 4 MPa, with the cycles given: the
model that made the campaign (the preset with its true effect) and the baseline diagnose
calibrated on the campaign's monotonic curves. A cycle's unloading modulus is what damage
changes, so where the baseline has absorbed an effect into its strengths, the two models'
unloading moduli should part even where their monotonic curves agree. The table gives, per
campaign, the RMS over pressures and cycles of (baseline - true) / true for the unloading
modulus, and for the q where each cycle began; and the same for the replicas' own scatter
(the standard error of the four-specimen mean, relative), the floor a difference must clear.

    python3 docs/diagnosis/cycles.py DIR [--cycle 0.006,0.008,0.009] [--unload-by 0.003]

Uses target/release/dem-cli (build it first); about 2 minutes for the 21 campaigns of a matrix on
2 cores.
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tomllib
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.path.join(ROOT, "target", "release", "dem-cli")
KEYS = ["emod", "kratio", "fric", "pb_emod", "pb_kratio", "pb_rmul", "pb_ten", "pb_coh",
        "pb_fa", "density", "damping"]
PRESSURES = ["1", "2", "4"]
REPLICAS = 4


def write_model(path, base, effects):
    with open(path, "w") as f:
        for k in KEYS:
            if k in base:
                f.write(f"{k} = {base[k]}\n")
        f.write("[effects]\n")
        for k, v in effects.items():
            f.write(f"{k} = {v}\n")


def cycles_of(run):
    """(start q MPa, unloading secant modulus MPa) of each cycle, from the run's summary.json."""
    with open(os.path.join(run, "summary.json")) as f:
        return [(c["start_deviatoric_mpa"], c["unloading_modulus_mpa"])
                for c in json.load(f).get("cycles", [])]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("dir")
    p.add_argument("--cycle", default="0.006,0.008,0.009")
    p.add_argument("--unload-by", default="0.003")
    a = p.parse_args()
    # One folder per protocol: a run found there is reused.
    work = os.path.join(a.dir, f"cycles-{a.cycle.replace(',', '-')}-by-{a.unload_by}")
    os.makedirs(work, exist_ok=True)
    truth = {c["file"][:-4]: c for c in
             tomllib.load(open(os.path.join(a.dir, "campaigns", "truth.toml"), "rb"))["campaign"]}
    names = sorted(n[:-5] for n in os.listdir(os.path.join(a.dir, "results"))
                   if n.endswith(".json") and n[:-5] in truth)
    if not names:
        sys.exit(f"{a.dir}/results holds no diagnosis of a campaign in truth.toml")
    specs = []
    for k in range(REPLICAS):
        s = os.path.join(work, f"specimen-{k + 1}.txt")
        if not os.path.exists(s):
            subprocess.run([BIN, "pack", "--rmin", "2.0", "--seed", str(k + 1), "--threads", "1",
                            "--out", s], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
        specs.append(s)
    start = {}  # the preset: what write_model leaves out is the preset's value
    models = {}
    for n in names:
        t = truth[n]
        true_name = "true-" + (t["effect"] if t["effect"] == "none" else f"{t['effect']}={t['value']}")
        effects = {} if t["effect"] == "none" else {t["effect"]: t["value"]}
        models[true_name] = (start, effects)
        base = json.load(open(os.path.join(a.dir, "results", n + ".json")))["baseline"]["model"]
        models["base-" + n] = (base, {})
    jobs = []
    for m, (base, eff) in models.items():
        write_model(os.path.join(work, m + ".toml"), base, eff)
        for pr in PRESSURES:
            for k, s in enumerate(specs):
                out = os.path.join(work, "runs", m, pr, str(k))
                if os.path.exists(os.path.join(out, "summary.json")):
                    continue
                cmd = [BIN, "triaxial", "--confining", pr, "--model", os.path.join(work, m + ".toml"),
                       "--specimen", s, "--strain-rate", "0.5", "--max-strain", "0.012",
                       "--output-every", "1e-4", "--threads", "1", "--seed", str(k + 1),
                       "--unload-by", a.unload_by, "--out", out]
                for c in a.cycle.split(","):
                    cmd += ["--cycle", c]
                jobs.append(cmd)

    def go(cmd):
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    with ThreadPoolExecutor(2) as ex:
        list(ex.map(go, jobs))

    def means(m):
        """Per (pressure, cycle): mean start q, mean modulus, relative standard error of it."""
        r = {}
        for pr in PRESSURES:
            per = [cycles_of(os.path.join(work, "runs", m, pr, str(k)))
                   for k in range(REPLICAS)]
            for c in range(min(len(x) for x in per)):
                qs = [x[c][0] for x in per]
                es = [x[c][1] for x in per]
                r[(pr, c)] = (statistics.mean(qs), statistics.mean(es),
                              statistics.stdev(es) / math.sqrt(REPLICAS) / statistics.mean(es))
        return r

    print(f"cycles at {a.cycle}, unloading by {a.unload_by}; RMS over 1/2/4 MPa and the cycles")
    print("| campaign | unloading modulus, baseline vs true | q at the cycle's start | replicas' standard error |")
    print("|---|---|---|---|")
    for n in names:
        t = truth[n]
        true_name = "true-" + (t["effect"] if t["effect"] == "none" else f"{t['effect']}={t['value']}")
        mt, mb = means(true_name), means("base-" + n)
        keys = [k for k in mt if k in mb]
        rms = lambda f: math.sqrt(sum(f(k) ** 2 for k in keys) / len(keys))
        de = rms(lambda k: (mb[k][1] - mt[k][1]) / mt[k][1])
        dq = rms(lambda k: (mb[k][0] - mt[k][0]) / mt[k][0])
        se = rms(lambda k: math.hypot(mt[k][2], mb[k][2]))
        print(f"| {n} | {100 * de:.1f} % | {100 * dq:.1f} % | {100 * se:.1f} % |")


main()
