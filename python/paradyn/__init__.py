"""paradyn from Python: the simulator's commands, the same code as the ``paradyn`` binary.

Each command function runs one simulation in native code with the GIL released and returns
a :class:`Result`: the summary (``summary.json``) as a dict, the run's main table as NumPy
arrays (``Result.series``; ``Result.frame`` as a pandas DataFrame when pandas is installed)
and the output directory with every file the command line writes (MCAP, plots, CSV, JSON).

>>> import paradyn
>>> r = paradyn.drop(set={"flight.initial.altitude_m": 300})
>>> r.summary["landing_time_s"]                                    # doctest: +SKIP
>>> r.series["z_m"]                                                 # doctest: +SKIP

``config`` is a TOML file (None: the built-in default, the paper's case); ``set`` a dict of
dotted keys to values, applied as the command line's ``--set KEY=VALUE`` (Python values are
written as TOML literals: numbers, booleans, strings, lists, dicts). ``out`` is a new or empty
directory (default: a fresh temporary one). Bad input raises :class:`InputError` naming the
key before anything is written; a run without a physical result (diverged, not landed)
raises :class:`RunFailed` after finalising its outputs; Ctrl-C stops the run as the command
line's does and raises ``KeyboardInterrupt``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Union

import numpy as np

from . import _paradyn

__all__ = [
    "ParadynError",
    "InputError",
    "RunFailed",
    "OutputError",
    "Result",
    "run",
    "drop",
    "dispersion",
    "carp",
    "stability",
    "coeffs",
    "inflate",
    "read_csv",
    "toml_literal",
    "COMMANDS",
]

__version__ = _paradyn.__version__

#: The commands :func:`run` accepts.
COMMANDS = tuple(_paradyn.commands())

#: The main table of each command's outputs (``Result.series``).
MAIN_TABLE = {
    "drop": "trajectory.csv",
    "dispersion": "landings.csv",
    "stability": "gust_response.csv",
    "coeffs": "coefficients.csv",
    "inflate": "inflation.csv",
    "fluid": "lineout.csv",
}


class ParadynError(Exception):
    """A run that did not succeed; ``exit_code`` is the command line's."""

    exit_code = 1

    def __init__(self, message: str, out_dir: Optional[Path] = None):
        super().__init__(message)
        self.message = message
        self.out_dir = out_dir


class InputError(ParadynError, ValueError):
    """Bad input (config, table, mesh, sounding): ``key`` names it. Nothing was written."""

    exit_code = 2

    def __init__(self, message: str, key: str):
        super().__init__(message)
        self.key = key


class RunFailed(ParadynError, RuntimeError):
    """The solver diverged or the run had no physical result; outputs are in ``out_dir``."""

    exit_code = 3


class OutputError(ParadynError, OSError):
    """An output could not be written."""

    exit_code = 1


def toml_literal(value: Any) -> str:
    """``value`` as a TOML literal (the right-hand side of ``--set KEY=VALUE``)."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, str):
        # A JSON string is a TOML basic string (the same escapes).
        return json.dumps(value)
    if isinstance(value, Mapping):
        items = ", ".join(f"{k} = {toml_literal(v)}" for k, v in value.items())
        return "{ " + items + " }"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as a TOML value")


def read_csv(path: Union[str, Path]) -> Dict[str, np.ndarray]:
    """A CSV written by paradyn as ``{column: array}``: float64 where every field is a number
    or empty (empty is NaN), else an array of strings."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    head, body = rows[0], rows[1:]
    out: Dict[str, np.ndarray] = {}
    for j, name in enumerate(head):
        col = [r[j] if j < len(r) else "" for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else math.nan for v in col])
        except ValueError:
            out[name] = np.array(col, dtype=str)
    return out


class Result:
    """One run's outputs."""

    def __init__(self, command: str, out_dir: Path, summary: dict):
        #: The command that ran.
        self.command = command
        #: The directory holding every output file.
        self.out_dir = out_dir
        #: ``summary.json`` as a dict.
        self.summary = summary
        name = MAIN_TABLE.get(command)
        path = out_dir / name if name else None
        #: The main table (``MAIN_TABLE``) as ``{column: array}``; empty when there is none.
        self.series: Dict[str, np.ndarray] = (
            read_csv(path) if path is not None and path.is_file() else {}
        )

    @property
    def frame(self):
        """``series`` as a pandas DataFrame, or None when pandas is not installed."""
        try:
            import pandas as pd
        except ImportError:
            return None
        return pd.DataFrame(self.series)

    def table(self, name: str) -> Dict[str, np.ndarray]:
        """Any CSV of the run (e.g. ``inflation.csv`` of a coupled drop) as arrays."""
        return read_csv(self.out_dir / name)

    def json(self, name: str) -> Any:
        """Any JSON file of the run (e.g. ``carp.json``, ``stability.json``)."""
        with open(self.out_dir / name) as f:
            return json.load(f)

    def __repr__(self) -> str:
        return f"paradyn.Result({self.command!r}, out_dir={str(self.out_dir)!r})"


def run(
    command: str,
    config: Optional[Union[str, Path]] = None,
    set: Optional[Mapping[str, Any]] = None,
    out: Optional[Union[str, Path]] = None,
) -> Result:
    """Run ``command`` (one of :data:`COMMANDS`) as ``paradyn COMMAND`` would."""
    sets = [f"{k}={toml_literal(v)}" for k, v in (set or {}).items()]
    made = out is None
    out_dir = Path(tempfile.mkdtemp(prefix=f"paradyn-{command}-")) if made else Path(out)
    cfg = None if config is None else os.fspath(config)
    status, text, key = _paradyn.run(command, os.fspath(out_dir), cfg, sets)
    if status == 0:
        return Result(command, out_dir, json.loads(text))
    if status == 2:
        if made:
            shutil.rmtree(out_dir, ignore_errors=True)
        raise InputError(text, key or "")
    if status == 3:
        raise RunFailed(text, out_dir)
    raise OutputError(text, out_dir)


def drop(config=None, set=None, out=None) -> Result:
    """``paradyn drop``: release to landing (``series``: trajectory.csv)."""
    return run("drop", config, set, out)


def dispersion(config=None, set=None, out=None) -> Result:
    """``paradyn dispersion``: Monte Carlo landings (``series``: landings.csv, one row per
    run; ``summary``: CEP, ellipses)."""
    return run("dispersion", config, set, out)


def carp(config=None, set=None, out=None) -> Result:
    """``paradyn carp``: the computed air release point (``summary``; ``json("carp.json")``
    has the iterations)."""
    return run("carp", config, set, out)


def stability(config=None, set=None, out=None) -> Result:
    """``paradyn stability``: trim, eigenvalues, gust response (``series``:
    gust_response.csv; ``json("stability.json")``)."""
    return run("stability", config, set, out)


def coeffs(config=None, set=None, out=None) -> Result:
    """``paradyn coeffs``: coupled coefficient sweep (``series``: coefficients.csv)."""
    return run("coeffs", config, set, out)


def inflate(config=None, set=None, out=None) -> Result:
    """``paradyn inflate``: coupled canopy inflation (``series``: inflation.csv)."""
    return run("inflate", config, set, out)
