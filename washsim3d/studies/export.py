"""``washsim3d export``: a run's signals, or a sweep's results table, for MATLAB, a
spreadsheet or a data frame.

- ``mat`` (``scipy.io.savemat``): one variable per signal, its shape as recorded (first axis
  time), and a struct ``units`` naming each variable's unit;
- ``csv``: one column per signal component (``foot_force_n[foot_front_left,z]``), a first
  header row of names and a second of units;
- ``parquet`` (pyarrow): the same columns, each field's unit in its metadata (``unit``).

A run directory gives ``trajectory.<ext>`` (its ``trajectory.npz``; the run must be
finished, summary status "ok"); a sweep directory (``results.csv``) gives
``sweep_results.<ext>`` (never results.csv itself: the sweep reads it back); both where
both exist.
"""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import names
from washsim3d.trajectory import Trajectory

FORMATS = ("mat", "csv", "parquet")

_AXES = {
    3: ("x", "y", "z"),
}
_GROUPS = (
    ("foot_", names.FEET),
    ("damper_", names.DAMPERS),
    ("mr_filtered", names.DAMPERS),
    ("bumper_", names.BUMPERS),
    ("wall_", names.WALLS),
    ("body_", names.POSE_BODIES),
)
"""Signal name prefix -> the names of its second axis (the first after time)."""

_SUFFIX_UNITS = (
    ("_rpm", "rpm"), ("_rad", "rad"), ("_m", "m"), ("_n", "N"), ("_s", "s"), ("_ns", "N s"),
    ("_kg", "kg"), ("_v", "V"), ("_a", "A"), ("_j", "J"),
)  # fmt: skip
"""A sweep column's unit from its name's suffix (the summary's naming rule); "1" otherwise."""


def _axis_names(name: str, size: int, *, depth: int) -> tuple[str, ...]:
    """Names of the entries of one trailing axis of signal ``name`` (``depth`` 0: the first)."""
    if depth == 0:
        for prefix, labels in _GROUPS:
            if name.startswith(prefix) and len(labels) == size:
                return labels
    if name == "body_quat_wxyz" and size == 4:
        return ("w", "x", "y", "z")
    return _AXES.get(size, tuple(str(i) for i in range(size)))


def columns(trajectory: Trajectory) -> list[tuple[str, str, np.ndarray]]:
    """(column name, unit, values (n,)) of every signal component, in the trajectory's order."""
    out = []
    for name, values in trajectory.signals.items():
        unit = trajectory.units.get(name, "")
        flat = values.reshape(len(values), -1)
        if values.ndim == 1:
            out.append((name, unit, values))
            continue
        labels = [()]
        for depth, size in enumerate(values.shape[1:]):
            axis = _axis_names(name, size, depth=depth)
            labels = [(*head, tail) for head in labels for tail in axis]
        for j, label in enumerate(labels):
            out.append((f"{name}[{','.join(label)}]", unit, flat[:, j]))
    return out


def _table_columns(path: Path) -> list[tuple[str, str, np.ndarray]]:
    """A sweep's results.csv as (column, unit, values): numbers as float (empty: NaN),
    text columns (run_id, status, grid values that are not numbers) as str."""
    try:
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise InputError("results.csv", str(path), f"a sweep's results table (CSV; {err})") from None
    if not rows or not rows[0]:
        raise InputError("results.csv", str(path), "a sweep's results table (a header row; it is empty)")
    header, body = rows[0], rows[1:]
    out = []
    for j, key in enumerate(header):
        cells = [r[j] if j < len(r) else "" for r in body]
        try:
            values: np.ndarray = np.array([float(c) if c != "" else np.nan for c in cells])
        except ValueError:
            values = np.array(cells, dtype=str)
        unit = next((u for suffix, u in _SUFFIX_UNITS if key.endswith(suffix)), "1")
        out.append((key, unit if values.dtype.kind == "f" else "", values))
    return out


def mat_name(name: str) -> str:
    """A MATLAB variable name for ``name``: letters, digits and _ (a grid key ``floor.mu``
    becomes ``floor_mu``), starting with a letter."""
    clean = re.sub(r"\W", "_", name)
    return clean if clean[:1].isalpha() else f"v_{clean}"


def _write_mat(path: Path, variables: dict[str, np.ndarray], units: dict[str, str]) -> None:
    from scipy.io import savemat

    named = {mat_name(k): v for k, v in variables.items()}
    savemat(path, {**named, "units": {mat_name(k): u for k, u in units.items()}}, long_field_names=True,
            do_compression=True)  # fmt: skip


def _write_csv(path: Path, cols: list[tuple[str, str, np.ndarray]]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow([c[0] for c in cols])
    writer.writerow([c[1] for c in cols])
    data = [c[2] for c in cols]
    for i in range(len(data[0]) if data else 0):
        writer.writerow([repr(float(v[i])) if v.dtype.kind == "f" else str(v[i]) for v in data])
    path.write_text(buffer.getvalue())


def _write_parquet(path: Path, cols: list[tuple[str, str, np.ndarray]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields = [pa.field(n, pa.from_numpy_dtype(v.dtype) if v.dtype.kind == "f" else pa.string(),
                       metadata={"unit": u}) for n, u, v in cols]  # fmt: skip
    arrays = [pa.array(v) if v.dtype.kind == "f" else pa.array(v.tolist()) for _, _, v in cols]
    pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), path)


def _check_format(fmt: str) -> None:
    if fmt not in FORMATS:
        raise InputError("--format", fmt, " | ".join(FORMATS))
    if fmt == "parquet":
        try:
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise InputError("--format", fmt, "mat or csv (parquet needs pyarrow, not installed)") from None


def export(run_dir: str | Path, *, fmt: str, out: str | Path | None = None) -> list[Path]:
    """Write ``run_dir``'s trajectory and/or sweep table as ``fmt`` (FORMATS) into ``out``
    (default: ``run_dir``); returns the files written. InputError: an unknown format, a
    directory without a finished run's trajectory.npz or a sweep's results.csv."""
    _check_format(fmt)
    run_dir = Path(run_dir)
    target = Path(out) if out is not None else run_dir
    trajectory_path, table_path = run_dir / "trajectory.npz", run_dir / "results.csv"
    summary_path = run_dir / "summary.json"
    if not trajectory_path.exists() and not table_path.exists():
        raise InputError(
            "RUN_DIR",
            str(run_dir),
            "a run directory with trajectory.npz (outputs.trajectory) or a sweep directory with results.csv",
        )
    if trajectory_path.exists():  # a run's signals: only a finished run's
        status = _summary(summary_path).get("status", "ok")
        if status != "ok":
            raise InputError("RUN_DIR", str(run_dir), f'a finished run (status "ok"), not this {status} one')
    _target(target)
    written = []
    if trajectory_path.exists():
        trajectory = _trajectory(trajectory_path)
        written.append(_write(target / f"trajectory.{fmt}", fmt, trajectory.signals, trajectory.units,
                              columns(trajectory)))  # fmt: skip
    if table_path.exists():
        cols = _table_columns(table_path)
        written.append(_write(target / f"sweep_results.{fmt}", fmt, {n: v for n, _, v in cols},
                              {n: u for n, u, _ in cols}, cols))  # fmt: skip
    return written


Column = tuple[str, str, np.ndarray]


def _summary(path: Path) -> dict[str, Any]:
    """The run's summary.json, an object; missing (the run never finished) or unreadable:
    an InputError naming the file."""
    if not path.exists():
        allowed = "a finished run (its summary.json is missing: the run did not finish)"
        raise InputError("RUN_DIR", str(path.parent), allowed)
    try:
        summary = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError("summary.json", str(path), f"a run's summary (JSON; {err})") from None
    if not isinstance(summary, dict):
        allowed = f"a run's summary (a JSON object, not {type(summary).__name__})"
        raise InputError("summary.json", str(path), allowed)
    return summary


def _trajectory(path: Path) -> Trajectory:
    """The run's trajectory.npz; a corrupt file is an InputError naming it (never advice to
    unpickle it)."""
    import zipfile

    try:
        return Trajectory.load(path)
    except (zipfile.BadZipFile, EOFError, ValueError, OSError, KeyError) as err:
        why = "not a numpy .npz archive" if "pickle" in str(err) else " ".join(str(err).split())[:100]
        raise InputError(
            "trajectory.npz", str(path), f"a run's trajectory (numpy .npz; this file is corrupt: {why})"
        ) from None


def _target(target: Path) -> None:
    """``--out``: a directory that is or can be made, and written to (not a file, /dev/null,
    /proc or /sys)."""
    import errno
    import os

    from washsim3d.studies.rundir import check_directory

    check_directory(target)
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError("--out", str(target), f"a directory this user can make ({err.strerror})") from None
    if not os.access(target, os.W_OK | os.X_OK):
        allowed = f"a directory this user can write ({os.strerror(errno.EACCES)})"
        raise InputError("--out", str(target), allowed)


def _write(
    path: Path, fmt: str, variables: dict[str, Any], units: dict[str, str], cols: list[Column]
) -> Path:
    from washsim3d.files import atomic_write

    # written under a temporary name and renamed: a full disk leaves no file under the final
    # name (and an older good export stays whole)
    if fmt == "mat":
        atomic_write(path, lambda tmp: _write_mat(tmp, variables, units))
    elif fmt == "csv":
        atomic_write(path, lambda tmp: _write_csv(tmp, cols))
    else:
        atomic_write(path, lambda tmp: _write_parquet(tmp, cols))
    return path


def table(paths: list[Path]) -> list[str]:
    """The lines ``washsim3d export`` prints: the files written."""
    return [f"wrote {p}" for p in paths]
