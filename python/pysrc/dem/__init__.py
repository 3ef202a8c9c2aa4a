"""dem: a 2D bonded-particle DEM for weak rock, driven from Python.

Each function runs the `dem-cli` command of the same name in this process (the Rust library,
not the binary): keyword arguments become the command's flags (``rmin=2.0`` is ``--rmin 2.0``,
``max_strain=0.01`` is ``--max-strain 0.01``, ``set={"pb_ten": 5}`` is ``--set pb_ten=5``, a
list repeats the flag, ``True`` is a bare flag), parsed by the CLI's own parser, so the
validation and the messages are the CLI's. See docs/python.md.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any

import numpy as np

from . import _dem

__version__: str = _dem.__version__

__all__ = [
    "DemError",
    "InputError",
    "UnstableError",
    "Run",
    "Curve",
    "cli",
    "flags",
    "pack",
    "uniaxial",
    "triaxial",
    "twhc",
    "compare",
    "calibrate",
    "diagnose",
    "sweep",
    "resume",
    "__version__",
]


class DemError(Exception):
    """A command failed; ``str(e)`` is exactly what dem-cli prints, ``e.code`` its exit code."""

    def __init__(self, message: str, code: int):
        super().__init__(message)
        self.message = message
        self.code = code


class InputError(DemError, ValueError):
    """Bad input (dem-cli's exit code 2): the message names the flag, the value and the
    accepted range. Raised before any output folder is made."""


class UnstableError(DemError):
    """The run became numerically unstable (exit code 3); the valid part is written."""


# The JSON a command writes into its folder, by command.
_JSON = ("summary.json", "report.json", "calibrate.json", "diagnose.json", "sweep.json")


class Curve:
    """curve.csv by column: ``curve["axial_strain"]`` or ``curve.axial_strain``, a numpy
    array (floats, or strings for text columns such as ``test`` and ``kind``)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        with open(self.path, newline="") as f:
            rows = list(csv.reader(f))
        self.columns: list[str] = rows[0] if rows else []
        body = rows[1:]
        self._data: dict[str, np.ndarray] = {}
        for j, name in enumerate(self.columns):
            values = [r[j] for r in body]
            try:
                self._data[name] = np.array([float(v) for v in values], dtype=float)
            except ValueError:
                self._data[name] = np.array(values, dtype=str)

    def __getitem__(self, name: str) -> np.ndarray:
        return self._data[name]

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["_data"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __contains__(self, name: str) -> bool:
        return name in self._data

    def __len__(self) -> int:
        return len(next(iter(self._data.values()))) if self._data else 0

    def __repr__(self) -> str:
        return f"Curve({str(self.path)!r}, {len(self)} rows, columns {self.columns})"

    def to_pandas(self):
        """The curve as a pandas DataFrame (needs pandas installed)."""
        import pandas as pd

        return pd.DataFrame({c: self._data[c] for c in self.columns})


class Run:
    """What a command wrote: ``out`` (its folder, or pack's specimen file), ``summary`` (the
    summary.json or the command's JSON as a dict, None if it writes none) and ``curve``
    (curve.csv as a :class:`Curve`, None if there is none)."""

    def __init__(self, command: str, out: Path | None):
        self.command = command
        self.out = out
        self.summary: dict | None = None
        self.curve: Curve | None = None
        if out is not None and out.is_dir():
            for name in _JSON:
                if (out / name).is_file():
                    import json

                    self.summary = json.loads((out / name).read_text())
                    break
            if (out / "curve.csv").is_file():
                self.curve = Curve(out / "curve.csv")

    def __repr__(self) -> str:
        return f"Run({self.command!r}, out={str(self.out) if self.out else None!r})"


def _text(v: Any) -> str:
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # the shortest text that reads back as the same double
    return str(v)


def flags(**kwargs: Any) -> list[str]:
    """The dem-cli flags for keyword arguments: ``max_strain=0.01`` -> ``--max-strain 0.01``,
    ``True`` -> a bare flag, ``False`` or ``None`` -> left out, a dict -> ``--NAME KEY=VALUE``
    per item, a list or tuple -> the flag repeated."""
    argv: list[str] = []
    for key, v in kwargs.items():
        flag = "--" + key.rstrip("_").replace("_", "-")
        if v is None or v is False:
            continue
        if v is True:
            argv.append(flag)
        elif isinstance(v, dict):
            for k, x in v.items():
                argv += [flag, f"{k}={_text(x)}"]
        elif isinstance(v, (list, tuple)):
            for x in v:
                argv += [flag, _text(x)]
        else:
            argv += [flag, _text(v)]
    return argv


def cli(*argv: str) -> int:
    """Runs ``dem-cli ARGV...`` in process, the arguments as given; returns the exit code
    (0, or 130 never: an interruption raises KeyboardInterrupt) and raises DemError on failure.
    ``--help`` text is printed."""
    code, message, interrupted = _dem.run([_text(a) for a in argv])
    if interrupted:
        raise KeyboardInterrupt(message or "interrupted")
    if code == 0:
        if message:
            print(message.rstrip("\n"))
        return 0
    message = message.rstrip("\n")
    if code == 2:
        raise InputError(message, code)
    if code == 3:
        raise UnstableError(message, code)
    raise DemError(message, code)


def _dirs() -> set[str]:
    try:
        return {e.name for e in os.scandir(".") if e.is_dir()}
    except OSError:
        return set()


def _command(command: str, positional: list[str], kwargs: dict[str, Any], default_out: str | None = None) -> Run:
    out = kwargs.get("out")
    before = _dirs() if out is None else set()
    try:
        cli(command, *positional, *flags(**kwargs))
    except KeyboardInterrupt as e:
        where = out if out is not None else _new_dir(before)
        if where is not None:
            e.add_note(f"the run is checkpointed: dem.resume({os.fspath(where)!r}) continues it")
        raise
    if out is None:
        out = default_out if default_out is not None else _new_dir(before)
    return Run(command, Path(out) if out is not None else None)


def _new_dir(before: set[str]) -> str | None:
    # The CLI picks a fresh folder named after the test (`uniaxial`, `uniaxial-2`, ...) when no
    # --out is given; it is the one folder that was not there before.
    new = sorted(_dirs() - before, key=lambda d: os.stat(d).st_mtime)
    return new[-1] if new else None


def pack(**kwargs: Any) -> Run:
    """``dem-cli pack``: packs a specimen; ``out`` is the specimen file (default specimen.txt)."""
    return _command("pack", [], kwargs, default_out="specimen.txt")


def uniaxial(**kwargs: Any) -> Run:
    """``dem-cli uniaxial``: unconfined compression (UCS)."""
    return _command("uniaxial", [], kwargs)


def triaxial(**kwargs: Any) -> Run:
    """``dem-cli triaxial``: biaxial compression at ``confining`` MPa."""
    return _command("triaxial", [], kwargs)


def twhc(**kwargs: Any) -> Run:
    """``dem-cli twhc``: the thick-walled hollow cylinder (or ``geometry="plate"``)."""
    return _command("twhc", [], kwargs)


def compare(**kwargs: Any) -> Run:
    """``dem-cli compare``: the model against ``measured`` curves or lab properties."""
    return _command("compare", [], kwargs)


def calibrate(**kwargs: Any) -> Run:
    """``dem-cli calibrate``: fits base micro-parameters to a measured campaign."""
    return _command("calibrate", [], kwargs)


def diagnose(**kwargs: Any) -> Run:
    """``dem-cli diagnose``: which effect the model lacks, against the campaign's noise."""
    return _command("diagnose", [], kwargs)


def sweep(**kwargs: Any) -> Run:
    """``dem-cli sweep``: one test for several values of a micro-parameter."""
    return _command("sweep", [], kwargs)


def resume(out: str | os.PathLike, **kwargs: Any) -> Run:
    """``dem-cli resume DIR``: continues a checkpointed run in its folder ``out``."""
    cli("resume", os.fspath(out), *flags(**kwargs))
    run = Run("resume", Path(out))
    return run
