#!/usr/bin/env python3
"""Golden-bytes regression guard: every `dem-cli` subcommand at coarse resolution, every output
file compared byte for byte (after normalisation) with the digests recorded in
`tests/golden/digests.txt`.

A regression guard, not a truth: the digests say "the bytes this commit wrote", so a refactor
that must not change results (issue 27's scaffold, the CSV writer, a file split) proves it by
`check` passing. A change that means to move results re-records on purpose (`record`) and says
so in its commit.

    python3 tests/golden/golden.py check            # build, run every case, compare (exit 1 on a difference)
    python3 tests/golden/golden.py record           # build, run every case, rewrite digests.txt
    python3 tests/golden/golden.py run DIR          # run every case into DIR and keep it, no comparison
    options: --bin PATH (a built dem-cli instead of `cargo build --release -p dem-cli`),
             --keep DIR (check/record: keep the run folder there), --only CASE[,CASE...]

Normalised before hashing, and nothing else: `wall_seconds`, the bench's throughput and peak
memory, the time taken printed in the human summaries, any `*version` field, and absolute paths
(the run folder becomes `<run>`, the repository `<repo>`). Every case passes relative paths
from the run folder, so paths rarely need it. Each command's stdout is kept as
`CASE/stdout.txt` and compared too; stderr (progress bars) is not.

Standard library only (Python 3.11), so it runs wherever the repository builds.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DIGESTS = Path(__file__).resolve().parent / "digests.txt"

# The coarse specimen every compression case shares: Rmin 2 mm, about 300 disks.
SPEC = "pack/specimen.txt"
# Twice the default strain rate and 1 % of axial strain: past the peak of the coarse specimen in
# a fraction of a second, which is all a bytes guard needs.
FAST = ["--strain-rate", "0.5", "--max-strain", "0.01"]
CAMPAIGN = "inputs/none-pack101.csv"
ROLLING_CAMPAIGN = "inputs/rolling-pack101.csv"
TABLE1 = "inputs/table1.csv"


@dataclass
class Case:
    """One command run from the run folder; its outputs are the folder `name` (or the files
    listed in `files`) and its stdout."""

    name: str
    args: list[str]
    files: list[str] = field(default_factory=list)  # outputs that are files, not the folder
    killed: bool = False  # SIGKILL after its first checkpoint, then `dem-cli resume`
    needs: list[str] = field(default_factory=lambda: ["pack"])  # cases whose outputs it reads


def cases() -> list[Case]:
    """Every subcommand of `dem-cli --help`, in dependency order (later cases read earlier
    cases' outputs)."""
    out = lambda n: ["--out", n]  # noqa: E731
    ucs = ["uniaxial", "--specimen", SPEC, *FAST, "--snapshots", "2", "--threads", "1"]
    return [
        Case("pack", ["pack", "--rmin", "2.0", "--seed", "1", "--threads", "1", "--out", SPEC], files=[SPEC], needs=[]),
        Case("uniaxial", [*ucs, "--json", *out("uniaxial")]),
        Case(
            "triaxial",
            [
                "triaxial", "--confining", "2", "--specimen", SPEC, *FAST, "--snapshots", "2",
                "--cycle", "0.003", "--effect", "rolling=0.2", "--effect", "softening=1",
                "--threads", "2", *out("triaxial"),
            ],
        ),
        Case(
            "triaxial-f32",
            [
                "triaxial", "--confining", "1", "--specimen", SPEC, *FAST, "--precision", "f32",
                "--material", "sandstone-12", "--set", "pb_ten=5", "--stop-at-peak",
                "--threads", "1", *out("triaxial-f32"),
            ],
        ),
        # The annulus packs its own specimen; a 100 mm annulus with a 24 mm hole is the smallest
        # that keeps 4 disk diameters across the hole at Rmin 2 mm, and fails near 11 MPa.
        Case(
            "twhc",
            [
                "twhc", "--rmin", "2.0", "--outer", "100", "--borehole", "24",
                "--pressure-rate", "100", "--pressure-max", "30", "--output-every", "1",
                "--threads", "2", *out("twhc"),
            ],
        ),
        Case(
            "twhc-hold",
            [
                "twhc", "--rmin", "2.0", "--outer", "100", "--borehole", "24",
                "--pressure-rate", "100", "--hold", "5", "--hold-time", "0.02",
                "--output-every", "1", "--threads", "1", *out("twhc-hold"),
            ],
        ),
        Case(
            "twhc-plate",
            [
                "twhc", "--geometry", "plate", "--rmin", "2.0", "--borehole", "24",
                "--max-strain", "0.01", "--threads", "2", *out("twhc-plate"),
            ],
        ),
        # compare runs a TWHC test with the default 15 mm hole, which needs Rmin 1.4 mm: the one
        # case finer than 2 mm, kept short by a 4 MPa ramp.
        Case(
            "twhc-fine",
            ["twhc", "--rmin", "1.4", "--pressure-max", "4", "--threads", "2", *out("twhc-fine")],
        ),
        Case(
            "compare-curves",
            ["compare", "--measured", CAMPAIGN, "--specimen", SPEC, "--strain-rate", "0.5", "--threads", "2", *out("compare-curves")],
        ),
        Case(
            "compare-table",
            [
                "compare", "--measured", TABLE1, "--test", "cement-12", "--material", "sandstone-12",
                "--specimen", SPEC, "--strain-rate", "0.5", "--threads", "2", *out("compare-table"),
            ],
        ),
        Case(
            "compare-twhc",
            ["compare", "--measured", "twhc-fine/curve.csv", "--rmin", "1.4", "--seed", "1", "--threads", "2", *out("compare-twhc")],
            needs=["twhc-fine"],
        ),
        Case(
            "compare-replicas",
            [
                "compare", "--measured", CAMPAIGN, "--test", "triaxial-2MPa", "--rmin", "2.0",
                "--replicas", "2", "--strain-rate", "0.5", "--json", "--threads", "2", *out("compare-replicas"),
            ],
        ),
        Case(
            "calibrate",
            [
                "calibrate", "--measured", CAMPAIGN, "--specimen", SPEC, "--strain-rate", "0.5",
                "--fit", "pb_ten,emod", "--budget", "5", "--threads", "2", *out("calibrate"),
            ],
        ),
        Case(
            "calibrate-twhc",
            [
                "calibrate", "--measured", "twhc-fine/curve.csv", "--rmin", "1.4", "--fit", "emod",
                "--budget", "3", "--threads", "2", *out("calibrate-twhc"),
            ],
            needs=["twhc-fine"],
        ),
        Case(
            "diagnose",
            [
                "diagnose", "--measured", ROLLING_CAMPAIGN, "--specimen", SPEC, "--budget", "7",
                "--candidates", "rolling,softening", "--next-test-kinds", "uniaxial",
                "--next-test-rates", "1,4", "--threads", "2", *out("diagnose"),
            ],
        ),
        Case(
            "sweep",
            ["sweep", "--param", "pb_ten=4,6", "--confining", "1", "--specimen", SPEC, *FAST, "--threads", "2", *out("sweep")],
        ),
        Case("effects", ["effects"], needs=[]),
        Case("effects-json", ["effects", "--json"], needs=[]),
        Case("bench", ["bench", "--packing", "inputs/packing.txt", "--steps", "200"]),
        Case("bench-json", ["bench", "--packing", "inputs/packing.txt", "--steps", "200", "--threads", "2", "--precision", "f32", "--json"]),
        # The uniaxial case again, killed after its first checkpoint and resumed: the same bytes
        # as the run never stopped (checked below, besides the digests).
        Case("resume", [*ucs, "--json", "--checkpoint-every", "500", *out("resume")], killed=True),
    ]


def prepare_inputs(run: Path) -> None:
    """Copies the fixtures the cases read into `run/inputs`, so every path passed is relative;
    the bench's packing (metres, `x y r`) is the coarse specimen's disks, written once it exists."""
    d = run / "inputs"
    d.mkdir(parents=True, exist_ok=True)
    for src in ["fixtures/hidden-effect/none-pack101.csv", "fixtures/hidden-effect/rolling-pack101.csv", "fixtures/lab/table1.csv"]:
        shutil.copyfile(REPO / src, d / Path(src).name)


def write_packing(run: Path) -> None:
    """The coarse specimen's disks in the bench's format: mm to metres by shifting the decimal
    point in the text (no float arithmetic to round differently between Pythons)."""
    lines = (run / SPEC).read_text().splitlines()
    start = lines.index("x_mm y_mm r_mm") + 1
    rows = ["# the golden case's coarse specimen, metres"]
    for l in lines[start:]:
        rows.append(" ".join(f"{x}e-3" for x in l.split()))
    (run / "inputs" / "packing.txt").write_text("\n".join(rows) + "\n")


def run_case(binary: Path, run: Path, c: Case) -> None:
    """Runs one case from `run`, its stdout into `c.name/stdout.txt`; exits on a failed run."""
    (run / c.name).mkdir(parents=True, exist_ok=True)
    if c.name == "bench":
        write_packing(run)
    stdout = run / c.name / "stdout.txt"
    cmd = ["nice", "-n", "10", str(binary), *c.args]
    if c.killed:
        # The output folder must not exist yet: the run makes it.
        shutil.rmtree(run / c.name)
        with open(os.devnull, "wb") as null:
            p = subprocess.Popen(cmd, cwd=run, stdout=null, stderr=null)
        ckpt = run / c.name / "checkpoint.bin"
        t0 = time.monotonic()
        while not ckpt.exists():
            if p.poll() is not None:
                sys.exit(f"golden: case {c.name} ended before its first checkpoint; lengthen it")
            if time.monotonic() - t0 > 60:
                p.kill()
                sys.exit(f"golden: case {c.name} wrote no checkpoint in 60 s")
            time.sleep(0.002)
        p.send_signal(signal.SIGKILL)
        p.wait()
        if (run / c.name / "summary.json").exists():
            sys.exit(f"golden: case {c.name} finished before it was killed; lengthen it")
        cmd = ["nice", "-n", "10", str(binary), "resume", c.name]
    r = subprocess.run(cmd, cwd=run, capture_output=True)
    if r.returncode != 0:
        sys.exit(f"golden: case {c.name} failed (exit {r.returncode}): {' '.join(cmd)}\n{r.stderr.decode(errors='replace')}")
    stdout.write_bytes(r.stdout)


# Fields that record time taken or the machine, not results: JSON keys (pretty and compact) and
# the bench's human table.
TIMED_KEYS = ["wall_seconds", "particle_steps_per_second", "peak_memory_mb"]
JSON_TIMED = re.compile(r'("(?:' + "|".join(TIMED_KEYS) + r')"\s*:\s*)-?[0-9.eE+-]+')
TABLE_TIMED = re.compile(r"^(" + "|".join(TIMED_KEYS) + r")(\s+)\S+$", re.M)
VERSION = re.compile(r'("[A-Za-z_]*version"\s*:\s*)"[^"]*"')
# The same field inside report.html, where the settings' JSON is HTML-escaped.
HTML_VERSION = re.compile(r'(&quot;[A-Za-z_]*version&quot;\s*:\s*)&quot;.*?&quot;')
# Time taken in the human summaries: "packed 299 disks in 0.2 s", "14113 steps, 0.3 s on 2 thread(s)".
SUMMARY_TIMED = re.compile(r"\b(in|steps,) [0-9.]+ s\b")


def normalise(data: bytes, run: Path) -> bytes:
    """The bytes with the fields that legitimately differ between runs replaced; binary files
    (none today) pass unchanged."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return data
    text = text.replace(str(run.resolve()), "<run>").replace(str(run), "<run>")
    text = text.replace(str(REPO), "<repo>")
    text = JSON_TIMED.sub(r'\1"<timed>"', text)
    text = TABLE_TIMED.sub(r"\1\2<timed>", text)
    text = VERSION.sub(r'\1"<version>"', text)
    text = HTML_VERSION.sub(r"\1&quot;<version>&quot;", text)
    text = SUMMARY_TIMED.sub(r"\1 <timed> s", text)
    return text.encode("utf-8")


def outputs(run: Path, c: Case) -> list[Path]:
    """The case's output files, relative to the run folder, sorted."""
    paths = [Path(f) for f in c.files] + [
        p.relative_to(run) for p in (run / c.name).rglob("*") if p.is_file()
    ]
    return sorted(set(paths))


def digests(binary: Path, run: Path, only: set[str] | None) -> dict[str, str]:
    """Runs every case (or those in `only`) and returns `path -> sha256` of each normalised
    output."""
    prepare_inputs(run)
    found: dict[str, str] = {}
    for c in cases():
        if only and c.name not in only:
            continue
        t0 = time.monotonic()
        run_case(binary, run, c)
        for p in outputs(run, c):
            found[p.as_posix()] = hashlib.sha256(normalise((run / p).read_bytes(), run)).hexdigest()
        print(f"  {c.name:<18} {time.monotonic() - t0:6.1f} s", file=sys.stderr)
    if not only or {"uniaxial", "resume"} <= only:
        same_as_whole(found)
    return found


def same_as_whole(found: dict[str, str]) -> None:
    """`resume` wrote what the run never stopped wrote (the README's promise), stdout apart
    (resume prints the summary, not --json)."""
    a = {k.split("/", 1)[1]: v for k, v in found.items() if k.startswith("uniaxial/") and not k.endswith("stdout.txt")}
    b = {k.split("/", 1)[1]: v for k, v in found.items() if k.startswith("resume/") and not k.endswith("stdout.txt")}
    if a != b:
        diff = sorted(set(a.items()) ^ set(b.items()))
        sys.exit(f"golden: the resumed run differs from the run never stopped: {diff}")


def read_digests() -> dict[str, str]:
    if not DIGESTS.exists():
        sys.exit(f"golden: {DIGESTS} is missing: run `golden.py record` first")
    d = {}
    for line in DIGESTS.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        h, p = line.split(None, 1)
        d[p] = h
    return d


def write_digests(d: dict[str, str]) -> None:
    head = (
        "# Golden-bytes regression guard (tests/golden/golden.py): sha256 of every normalised output\n"
        "# of every case. Not a truth: the bytes of the commit that recorded it. Re-record on purpose\n"
        "# (`python3 tests/golden/golden.py record`) and say why in the commit.\n"
    )
    body = "".join(f"{h}  {p}\n" for p, h in sorted(d.items()))
    DIGESTS.write_text(head + body)


def build() -> Path:
    subprocess.run(["nice", "-n", "10", "cargo", "build", "--release", "-q", "-p", "dem-cli"], cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return (target / "release" / "dem-cli").resolve()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["check", "record", "run"])
    ap.add_argument("dir", nargs="?", help="run: the folder to run the cases in (kept)")
    ap.add_argument("--bin", type=Path, help="a built dem-cli (default: cargo build --release -p dem-cli)")
    ap.add_argument("--keep", type=Path, help="check/record: run in this folder and keep it")
    ap.add_argument("--only", help="comma-separated case names (check compares only their files)")
    a = ap.parse_args()
    known = {c.name for c in cases()}
    only = set(a.only.split(",")) if a.only else None
    if only and not only <= known:
        ap.error(f"--only: unknown case(s) {sorted(only - known)}; cases: {', '.join(sorted(known))}")
    if only:
        # The cases they read from run too (and are compared too).
        only |= {n for c in cases() if c.name in only for n in c.needs}
    if a.mode == "run" and not a.dir:
        ap.error("run needs DIR")
    if a.mode == "record" and only:
        ap.error("record runs every case (--only would drop the others' digests)")
    binary = a.bin.resolve() if a.bin else build()
    if not binary.is_file():
        ap.error(f"--bin {binary}: no such file")
    where = Path(a.dir) if a.mode == "run" else a.keep
    if where is not None:
        if where.exists() and any(where.iterdir()):
            ap.error(f"{where} must be new or empty")
        where.mkdir(parents=True, exist_ok=True)
        run = where.resolve()
    else:
        run = Path(tempfile.mkdtemp(prefix="dem-golden-"))
    t0 = time.monotonic()
    try:
        found = digests(binary, run, only)
    finally:
        if where is None:
            shutil.rmtree(run, ignore_errors=True)
    took = time.monotonic() - t0
    if a.mode == "run":
        print(f"golden: {len(found)} files in {run} ({took:.0f} s)")
    elif a.mode == "record":
        write_digests(found)
        print(f"golden: recorded {len(found)} digests in {DIGESTS.relative_to(REPO)} ({took:.0f} s)")
    else:
        want = read_digests()
        if only:
            want = {p: h for p, h in want.items() if p.split("/", 1)[0] in only}
        changed = sorted(p for p in want.keys() & found.keys() if want[p] != found[p])
        missing = sorted(want.keys() - found.keys())
        new = sorted(found.keys() - want.keys())
        for label, ps in [("differs", changed), ("missing", missing), ("new", new)]:
            for p in ps:
                print(f"  {label:<8} {p}")
        if changed or missing or new:
            hint = "" if a.keep else " (rerun with --keep DIR to inspect, and `run DIR` on the base to diff)"
            sys.exit(f"golden: FAILED, {len(changed)} differ, {len(missing)} missing, {len(new)} new{hint}")
        print(f"golden: ok, {len(found)} files identical ({took:.0f} s)")


if __name__ == "__main__":
    main()
