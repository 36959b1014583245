"""The log of a closed-loop run as files: CSV and NPZ, written and read back.

A run is a mapping of numpy arrays, one row per control step (the
attributes of a ``cspr.SimResult``, see :func:`run_arrays`). The CSV has a
header row of names with units (``t [s]``, ``x_ref [m]``, ``T1 [N]``) and
each value as the shortest decimal that reads back to the same float64; the
NPZ has one array per quantity and ``units``, a JSON object of each array's
unit(s).
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from typing import IO, Any, Dict, List, Mapping, Optional

import numpy as np

from . import _cspr
from ._check import invalid, real

_POSE = ("x", "y", "z", "delta")
_PAIRS = ("1", "2", "3", "4")
#: The per-step arrays of a result that a log keeps, in log order.
KEYS = (
    "t",
    "q",
    "qd",
    "q_ref",
    "qd_ref",
    "qdd_ref",
    "alpha",
    "alpha_ref",
    "tau",
    "tau_ff",
    "tau_fb",
    "tension",
    "roll_pitch",
    "cable_tension",
    "payload",
    "segment",
)

#: The shape of one row of each array of :data:`KEYS` (a log array is
#: (N,) + this, N the rows of ``t``).
ROW_SHAPES: Dict[str, tuple] = {
    **{k: (4,) for k in KEYS},
    "t": (),
    "roll_pitch": (2,),
    "cable_tension": (4, 2),
    "payload": (),
    "segment": (),
}

#: Arrays every log has.
REQUIRED = ("t", "q", "tension")


def check_run(run: Any, where: str = "run") -> None:
    """Checks a run's arrays (a mapping as :func:`run_arrays` gives or
    :func:`read_npz` reads): the :data:`REQUIRED` ones present, ``t`` a
    non-empty (N,) array of finite, non-decreasing times, and each array
    of :data:`KEYS` it has of shape (N,) + :data:`ROW_SHAPES`, real and
    finite. Raises ``cspr.InvalidInputError`` naming `where` and the key."""

    def bad(key: str, why: str) -> _cspr.InvalidInputError:
        return invalid(f"{where}[{key!r}]", why)

    if not isinstance(run, Mapping):
        raise _cspr.InvalidInputError(
            f"{where}: expected a mapping of a run's arrays, got {type(run).__name__}"
        )
    for key in REQUIRED:
        if key not in run:
            raise bad(key, "missing (a log of cspr simulate has t, q and tension)")
    n = None
    for key in KEYS:
        if key not in run:
            continue
        a = np.asarray(run[key])
        if a.dtype.kind not in "iuf":
            raise bad(key, f"expected real numbers, got dtype {a.dtype}")
        want = ROW_SHAPES[key]
        if n is None:  # t, the first key
            if a.ndim != 1 or len(a) == 0:
                raise bad(key, f"expected a non-empty (N,) array, got shape {a.shape}")
            n = len(a)
        if a.shape != (n, *want):
            raise bad(key, f"expected shape {(n, *want)} (N = {n} rows of t), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise bad(key, "non-finite value")
        if key == "t" and np.any(np.diff(a) < 0):
            raise bad(key, "times must not decrease")


def _columns(run: Mapping[str, np.ndarray]) -> List[tuple]:
    """(key, column names, unit or units) of each array of `run` in the log."""
    cols: List[tuple] = [("t", ["t"], "s")]
    specs = [
        ("q", list(_POSE), ("m", "m", "m", "rad")),
        ("q_ref", [f"{a}_ref" for a in _POSE], ("m", "m", "m", "rad")),
        ("qd", [f"{a}d" for a in _POSE], ("m/s", "m/s", "m/s", "rad/s")),
        ("qdd_ref", [f"{a}dd_ref" for a in _POSE], ("m/s^2", "m/s^2", "m/s^2", "rad/s^2")),
        ("alpha", [f"alpha{i}" for i in _PAIRS], ("rad",) * 4),
        ("alpha_ref", [f"alpha{i}_ref" for i in _PAIRS], ("rad",) * 4),
        ("tau", [f"tau{i}" for i in _PAIRS], ("N m",) * 4),
        ("tau_ff", [f"tau{i}_ff" for i in _PAIRS], ("N m",) * 4),
        ("tau_fb", [f"tau{i}_fb" for i in _PAIRS], ("N m",) * 4),
        ("tension", [f"T{i}" for i in _PAIRS], ("N",) * 4),
        ("roll_pitch", ["roll", "pitch"], ("rad", "rad")),
        ("cable_tension", [f"T{i}{c}" for i in _PAIRS for c in "ul"], ("N",) * 8),
    ]
    for key, names, units in specs:
        if key in run:
            cols.append((key, names, units))
    cols.append(("payload", ["payload"], "kg"))
    if "segment" in run:
        cols.append(("segment", ["segment"], "-"))
    return cols


def csv_header(run: Mapping[str, np.ndarray]) -> List[str]:
    """The CSV column names with units, e.g. ``t [s]``, ``x_ref [m]``, ``T1 [N]``."""
    out = []
    for _key, names, units in _columns(run):
        units = units if isinstance(units, tuple) else (units,)
        out += [f"{n} [{u}]" for n, u in zip(names, units)]
    return out


def csv_matrix(run: Mapping[str, np.ndarray]) -> np.ndarray:
    """The CSV rows: one per control step, columns as :func:`csv_header`."""
    parts = []
    for key, _names, _units in _columns(run):
        a = np.asarray(run[key], dtype=float)
        parts.append(a.reshape(len(a), -1))
    return np.hstack(parts)


def write_csv(f: IO[str], run: Mapping[str, np.ndarray]) -> None:
    """Writes the log as CSV to the text file `f`."""
    f.write(",".join(csv_header(run)) + "\n")
    # Each number as repr() writes it, formatted in Rust (a few times faster than repr()).
    f.write(_cspr._csv_rows(np.ascontiguousarray(csv_matrix(run), dtype=np.float64)))


#: Arrays of an NPZ log that are not per step: the robot (JSON text) and
#: the plan's waypoints (n, 4) with their names (n,).
EXTRAS = ("robot", "waypoints", "waypoint_names")


def write_npz(
    f: IO[bytes], run: Mapping[str, np.ndarray], extra: Optional[Mapping[str, Any]] = None
) -> None:
    """Writes the log as NPZ to the binary file `f`, with the arrays of
    `extra` (keys of :data:`EXTRAS`) beside it."""
    units: Dict[str, Any] = {}
    for key, _names, u in _columns(run):
        units[key] = list(u) if isinstance(u, tuple) else u
    more = {k: np.asarray(v) for k, v in (extra or {}).items() if v is not None}
    unknown = sorted(set(more) - set(EXTRAS))
    if unknown:
        raise ValueError(f"extra: unknown keys {unknown}; known: {list(EXTRAS)}")
    np.savez(f, **{k: np.asarray(run[k]) for k in units}, **more, units=json.dumps(units))


def _open(path: Any, mode: str) -> IO:
    """The file `path` (str or os.PathLike; not an int, which open() would
    take for a file descriptor) open in `mode`; an OSError becomes
    ``cspr.MissingFileError`` or ``cspr.FileError`` naming it, as the
    robot and scenario loaders do."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: expected a file name, got {path!r:.60}")
    try:
        return open(path, mode, **({} if "b" in mode else {"encoding": "utf-8"}))
    except OSError as e:
        kind = _cspr.MissingFileError if isinstance(e, FileNotFoundError) else _cspr.FileError
        raise kind(f"{os.fspath(path)!s}: {e.strerror or e}") from None


#: The first bytes of an NPZ file (a zip archive).
_ZIP_MAGIC = b"PK\x03\x04"


def read_npz(path: str) -> Dict[str, np.ndarray]:
    """The log written by :func:`write_npz`, as a dict of arrays (the
    extras included, ``units`` left out), checked by :func:`check_run`.

    A file that is not such a log raises ``cspr.ParseError`` naming `path`
    (a file that cannot be opened, ``cspr.FileError``, an OSError)."""
    with _open(path, "rb") as f:
        if f.read(len(_ZIP_MAGIC)) != _ZIP_MAGIC:
            raise _cspr.ParseError(f"{path}: not an NPZ log of cspr (not a zip archive of arrays)")
    try:
        with np.load(path, allow_pickle=False) as z:
            run = {k: np.asarray(z[k]) for k in z.files if k != "units"}
    except (ValueError, EOFError, KeyError, zipfile.BadZipFile) as e:
        raise _cspr.ParseError(f"{path}: not an NPZ log of cspr ({type(e).__name__}: {e})") from None
    try:
        check_run(run, where=str(path))
    except _cspr.InvalidInputError as e:
        raise _cspr.ParseError(f"{e} (not an NPZ log of cspr)") from None
    return run


def read_summary(path: str) -> Dict[str, Any]:
    """A run summary written as JSON (``summary.json`` of ``cspr
    simulate``), with its slack intervals and threshold checked
    (:func:`slack_intervals`, :func:`slack_threshold`). A file that is not
    such a summary raises ``cspr.ParseError`` naming `path`."""
    with _open(path, "r") as f:
        try:
            summary = json.load(f)
        except (ValueError, RecursionError) as e:
            raise _cspr.ParseError(f"{path}: not a JSON run summary ({e})") from None
    try:
        slack_intervals(summary, where=str(path))
        slack_threshold(summary, where=str(path))
    except _cspr.InvalidInputError as e:
        raise _cspr.ParseError(f"{e} (not a run summary of cspr)") from None
    return summary


def run_arrays(result, plan=None, dt: float = 1e-3) -> Dict[str, np.ndarray]:
    """The per-step arrays of a simulation result (those of :data:`KEYS` it
    has), plus the reference acceleration ``qdd_ref`` (from the result or,
    failing that, from ``plan.sample(dt)`` on the same control instants)."""
    run: Dict[str, np.ndarray] = {}
    for key in KEYS:
        v = getattr(result, key, None)
        if v is not None:
            run[key] = np.asarray(v)
    n = len(run["t"])
    if "qdd_ref" not in run and plan is not None:
        qdd = np.asarray(plan.sample(dt)["qdd"], dtype=float)
        if len(qdd) < n:  # the run went on after the plan's end: held at rest
            qdd = np.vstack([qdd, np.zeros((n - len(qdd), 4))])
        run["qdd_ref"] = qdd[:n]
    return run


def _summary(summary: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(summary, Mapping):
        raise _cspr.InvalidInputError(
            f"{where}: expected a mapping (a run's summary()), got {type(summary).__name__}"
        )
    return summary


def _number(value: Any, what: str) -> float:
    """A finite number of a summary (a file: a wrong type is bad content,
    InvalidInputError, not a TypeError)."""
    try:
        v = real(what, value)
    except TypeError as e:
        raise invalid(what, str(e).split(": ", 1)[1]) from None
    if not math.isfinite(v):
        raise invalid(what, f"expected a finite number, got {v!r}")
    return v


def slack_threshold(summary: Mapping[str, Any], where: str = "summary") -> float:
    """A run summary's slack threshold, N (``slack_threshold``, or
    ``tension_min`` in the summaries of earlier versions; 0 if neither).
    Anything but a finite number (or None) raises ``cspr.InvalidInputError``."""
    s = _summary(summary, where)
    key = "slack_threshold" if "slack_threshold" in s else "tension_min"
    value = s.get(key)
    return 0.0 if value is None else _number(value, f"{where}[{key!r}]")


def slack_intervals(summary: Mapping[str, Any], where: str = "summary") -> List[Dict[str, Any]]:
    """The slack intervals of a run summary (``summary["overall"]
    ["slack_intervals"]``, none if absent), each a mapping with ``pair``
    (0 to 3), ``start`` and ``end`` (s). A malformed entry raises
    ``cspr.InvalidInputError`` naming it."""
    overall = _summary(summary, where).get("overall")
    if overall is None:
        return []
    overall = _summary(overall, f"{where}['overall']")
    intervals = overall.get("slack_intervals")
    if intervals is None:
        return []
    what = f"{where}['overall']['slack_intervals']"
    if not isinstance(intervals, list):
        raise _cspr.InvalidInputError(f"{what}: expected a list, got {type(intervals).__name__}")
    out = []
    for k, iv in enumerate(intervals):
        if not isinstance(iv, Mapping):
            raise _cspr.InvalidInputError(f"{what}[{k}]: expected a mapping, got {iv!r:.60}")
        for key in ("pair", "start", "end"):
            if key not in iv:
                raise _cspr.InvalidInputError(f"{what}[{k}]: no {key!r}")
            _number(iv[key], f"{what}[{k}][{key!r}]")
        pair = iv["pair"]
        if not (isinstance(pair, (int, np.integer)) and 0 <= pair < len(_PAIRS)):
            raise _cspr.InvalidInputError(
                f"{what}[{k}]['pair']: expected an integer from 0 to {len(_PAIRS) - 1}, got {pair!r}"
            )
        out.append(dict(iv))
    return out
