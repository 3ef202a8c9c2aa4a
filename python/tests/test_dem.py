"""The Python package against the CLI: real coarse runs (a specimen packed at Rmin 2 mm, one
thread, strain rate 0.5 /s to 1 % axial strain), the same bytes as target/release/dem-cli for
the same inputs, the CLI's messages for bad input, Ctrl-C that leaves a resumable run, and
progress on sys.stderr."""

from __future__ import annotations

import _thread
import importlib.metadata
import io
import json
import os
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import dem

REPO = Path(__file__).resolve().parents[2]
# The binary the package's outputs are compared with, by path (no dem-cli on the PATH needed):
# DEM_CLI_BIN, else the release build, else the one `cargo test --workspace` builds (CI's, so
# CI needs no release build; the bytes are the same).
_BUILT = [REPO / "target" / p / "dem-cli" for p in ("release", "debug")]
BIN = Path(os.environ.get("DEM_CLI_BIN") or next((b for b in _BUILT if b.is_file()), _BUILT[0]))
needs_bin = pytest.mark.skipif(
    not BIN.is_file(),
    reason=f"{BIN} not built (cargo build --release -p dem-cli): no comparison with the CLI's bytes",
)

FAST = dict(strain_rate=0.5, max_strain=0.01, threads=1)


def cli(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def spec(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "coarse.txt"
    r = dem.pack(rmin=2.0, seed=1, threads=1, out=p)
    assert r.out == p and p.is_file()
    return p


def test_version_is_the_crates():
    cargo = tomllib.loads((REPO / "Cargo.toml").read_text())
    assert dem.__version__ == cargo["workspace"]["package"]["version"]
    assert importlib.metadata.version("dem") == dem.__version__


def test_flags_from_keywords():
    assert dem.flags(max_strain=0.01, set={"pb_ten": 5}, effect=["rolling=0.2"], json=True, quiet=False) == [
        "--max-strain", "0.01", "--set", "pb_ten=5", "--effect", "rolling=0.2", "--json",
    ]


@needs_bin
def test_pack_same_bytes_as_cli(spec, tmp_path):
    r = cli("pack", "--rmin", "2.0", "--seed", "1", "--threads", "1", "--out", tmp_path / "cli.txt")
    assert r.returncode == 0, r.stderr
    assert spec.read_bytes() == (tmp_path / "cli.txt").read_bytes()


def test_uniaxial_run_object(spec, tmp_path):
    r = dem.uniaxial(specimen=spec, out=tmp_path / "ucs", **FAST)
    assert r.out == tmp_path / "ucs"
    assert isinstance(r.summary, dict) and r.summary["complete"] is True
    c = r.curve
    assert c.columns[:3] == ["test", "kind", "confining_mpa"]
    assert c["axial_strain"].dtype == np.float64 and len(c) > 10
    assert np.all(np.diff(c.axial_strain) >= 0)
    assert c.deviatoric_mpa.max() > 0


def same_summary(a: Path, b: Path):
    x, y = (json.loads(p.read_text()) for p in (a, b))
    for s in (x, y):
        s.pop("wall_seconds", None)
        s.get("run", {}).pop("wall_seconds", None)
    assert x == y


@needs_bin
@pytest.mark.parametrize(
    "command, extra, flags",
    [
        ("uniaxial", {}, []),
        ("triaxial", {"confining": 2.0, "set": {"pb_ten": 5}}, ["--confining", "2.0", "--set", "pb_ten=5"]),
    ],
)
def test_same_curve_bytes_as_cli(spec, tmp_path, command, extra, flags):
    r = getattr(dem, command)(specimen=spec, out=tmp_path / "py", **FAST, **extra)
    p = cli(command, "--specimen", spec, "--strain-rate", "0.5", "--max-strain", "0.01",
            "--threads", "1", *flags, "--out", tmp_path / "cli")
    assert p.returncode == 0, p.stderr
    assert (r.out / "curve.csv").read_bytes() == (tmp_path / "cli" / "curve.csv").read_bytes()
    same_summary(r.out / "summary.json", tmp_path / "cli" / "summary.json")


def test_default_folder_is_found(spec, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = dem.uniaxial(specimen=spec, **FAST)
    assert r.out is not None and r.out.is_dir() and (r.out / "curve.csv").is_file()
    assert r.summary is not None


@needs_bin
@pytest.mark.parametrize(
    "kwargs, argv, names",
    [
        ({"rmin": -1.0}, ["--rmin", "-1.0"], ["--rmin", "-1", "accepted > 0"]),
        ({"strain_rate": -1.0}, ["--strain-rate", "-1.0"], ["--strain-rate", "-1", "accepted (0, 1000]"]),
        ({"set": {"pb_ten": -5}}, ["--set", "pb_ten=-5"], ["pb_ten", "-5", "accepted (0, 100000] MPa"]),
        ({"max_strain": 2.0}, ["--max-strain", "2.0"], ["--max-strain", "2", "accepted (0, 0.5]"]),
        ({"no_such_flag": 1}, ["--no-such-flag", "1"], ["--no-such-flag"]),
    ],
)
def test_bad_input_raises_the_clis_text(spec, tmp_path, kwargs, argv, names):
    # --rmin is checked when the command packs its own specimen, so that case loads none.
    loaded = {} if "rmin" in kwargs else {"specimen": spec}
    with pytest.raises(dem.InputError) as e:
        dem.uniaxial(**loaded, **kwargs, out=tmp_path / "bad")
    assert isinstance(e.value, ValueError) and e.value.code == 2
    p = cli("uniaxial", *dem.flags(**loaded), *argv, "--out", tmp_path / "bad-cli")
    assert p.returncode == 2
    assert str(e.value) == p.stderr.rstrip("\n")
    for n in names:
        assert n in str(e.value)
    assert not (tmp_path / "bad").exists()


def test_bad_input_without_the_binary(tmp_path):
    with pytest.raises(dem.InputError, match=r"^error: invalid --rmin \(mm\) = -1: accepted > 0$"):
        dem.uniaxial(rmin=-1.0, out=tmp_path / "bad")
    assert not (tmp_path / "bad").exists()


class Stderr(io.StringIO):
    """A sys.stderr that keeps what is written and can press Ctrl-C at the first progress line."""

    def __init__(self, interrupt: bool = False):
        super().__init__()
        self.interrupt = interrupt

    def write(self, s):
        if self.interrupt and "axial strain" in s:
            self.interrupt = False
            _thread.interrupt_main()  # as if the user pressed Ctrl-C now, mid-run
        return super().write(s)


def test_progress_goes_to_sys_stderr_and_quiet_silences_it(spec, tmp_path, monkeypatch):
    monkeypatch.setenv("DEM_PROGRESS_SECONDS", "0.05")
    err = Stderr()
    monkeypatch.setattr(sys, "stderr", err)
    dem.uniaxial(specimen=spec, out=tmp_path / "a", threads=1, max_strain=0.01)
    lines = [l for l in err.getvalue().splitlines() if "axial strain" in l]
    assert lines and all(l.startswith("[00:") for l in lines), err.getvalue()
    err = Stderr()
    monkeypatch.setattr(sys, "stderr", err)
    dem.uniaxial(specimen=spec, out=tmp_path / "b", threads=1, max_strain=0.01, quiet=True)
    assert "axial strain" not in err.getvalue()


def test_ctrl_c_raises_and_leaves_a_resumable_run(spec, tmp_path, monkeypatch):
    monkeypatch.setenv("DEM_PROGRESS_SECONDS", "0.05")
    # Ctrl-C as an interpreter or a notebook has it: a process started in the background of a
    # non-interactive shell inherits SIGINT ignored, and then interrupt_main() does nothing
    # (the test said "DID NOT RAISE" when CI itself was started that way).
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        monkeypatch.setattr(sys, "stderr", Stderr(interrupt=True))
        out = tmp_path / "stopped"
        args = dict(specimen=spec, threads=1, max_strain=0.01)
        with pytest.raises(KeyboardInterrupt):
            dem.uniaxial(out=out, **args)
    finally:
        signal.signal(signal.SIGINT, old)
    assert (out / "checkpoint.bin").is_file()
    assert json.loads((out / "summary.json").read_text())["complete"] is False
    r = dem.resume(out)
    assert r.summary["complete"] is True
    whole = dem.uniaxial(out=tmp_path / "whole", **args)
    assert (out / "curve.csv").read_bytes() == (whole.out / "curve.csv").read_bytes()


def test_to_pandas(spec, tmp_path):
    pd = pytest.importorskip("pandas", reason="pandas not installed: .to_pandas() untested")
    df = dem.uniaxial(specimen=spec, out=tmp_path / "ucs", **FAST).curve.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns)[:2] == ["test", "kind"]
