"""Sweeps: a grid of scenarios, run in processes (or on a Dask cluster), one results table.

Sweep file (TOML)::

    name = "walk_map"
    scenario = "walk_nominal.toml"          # relative to the sweep file
    [grid]                                  # scenario keys -> lists of values
    "load.unbalance_kg" = [0.5, 1.5, 3.5]
    "program.spin_rpm" = [600.0, 1000.0]
    [set]                                   # applied to every run
    "run.baseline" = false

Grid and set keys are scenario keys (``section.key``, ``machine.set.<parameter path>``;
:func:`washsim3d.scenario.scenario_keys`); a key may be written quoted or as a TOML dotted
key. The file (strict types, no unknown keys) and every grid point, as a whole scenario,
are validated before any run starts; an error names the sweep file, the key path
(``grid."load.unbalance_kg"``), the run, the value and what is allowed.

Each run is a run directory ``<out>/<run id>``; ``results.csv`` has one row per run and
is rewritten atomically after every finished run. A sweep started again skips the runs
whose ``summary.json`` is complete, so an interrupted sweep resumes without redoing or
losing finished runs.
"""

from __future__ import annotations

import csv
import difflib
import hashlib
import io
import itertools
import json
import math
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.files import read_toml, write_text
from washsim3d.scenario import Scenario, flatten_tables, load_scenario, pydantic_error, scenario_keys

RESULT_KEYS = (
    "walk_m",
    "walk_yaw_rad",
    "baseline_walk_m",
    "max_tub_amplitude_m",
    "max_f_ver_n",
    "max_f_hor_n",
    "f_hor_over_f_ver",
    "first_slide_rpm",
    "sdof_first_slide_rpm",
    "lift_off_s",
    "min_clearance_m",
    "min_f_rsf_measured_n",
)


@dataclass(frozen=True)
class SweepRun:
    run_id: str
    changes: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    name: str
    base: Scenario
    runs: tuple[SweepRun, ...]
    grid_keys: tuple[str, ...]


MAX_RUNS = 10_000
"""The most grid points a sweep may have (each is validated before any run starts)."""


class SweepFile(BaseModel):
    """The sweep file's keys and types (strict: unknown keys and wrong types are refused)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")] | None = None
    description: str = ""
    scenario: str
    grid: Annotated[dict[str, Annotated[list[Any], Field(min_length=1)]], Field(min_length=1)]
    set: dict[str, Any] = {}

    @field_validator("grid", "set", mode="before")
    @classmethod
    def _flatten(cls, value: Any) -> Any:
        return flatten_tables(value)


def _sweep_tables(loc: tuple[Any, ...]) -> tuple[str, list[str]] | None:
    return ("the sweep file's top level", list(SweepFile.model_fields)) if not loc else None


def _check_key(key: str, values: Any, table: str, *, where: str) -> None:
    """A grid or set key must be a scenario key (``section.key`` or ``machine.set.<parameter>``)."""
    keys = scenario_keys()
    if key in keys or (key.startswith("machine.set.") and len(key) > len("machine.set.")):
        return
    allowed = "a scenario key: " + ", ".join(keys) + " or machine.set.<parameter path>"
    close = difflib.get_close_matches(key, keys, n=1)
    if close:
        allowed += f" (did you mean {close[0]!r}?)"
    raise InputError(f'{table}."{key}"', values, allowed, where=where)


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every grid point is validated as a scenario up front.

    Errors name the sweep file, the key path (``grid."load.unbalance_kg"``; a grid point's
    error also names the run and its values), the value and what is allowed.
    """
    path = Path(path)
    where = str(path)
    raw = read_toml(path, what="sweep")
    try:
        data = SweepFile.model_validate(raw)
    except ValidationError as err:
        error = pydantic_error(err, where, tables=_sweep_tables)
        if error.field.startswith(("grid.", "set.")):  # quote the scenario key: grid."load.x"
            table, _, rest = error.field.partition(".")
            key, bracket, index = rest.partition("[")
            error = InputError(f'{table}."{key}"{bracket}{index}', error.value, error.allowed, where=where)
        raise error from None
    base_path = Path(data.scenario)
    if not base_path.is_absolute():
        base_path = path.parent / base_path
    if not base_path.is_file():
        raise InputError(
            "scenario", data.scenario, "an existing scenario file (relative to the sweep file)", where=where
        )
    try:
        base = load_scenario(base_path)
    except InputError as err:
        raise InputError(
            err.field, err.value, err.allowed, where=f"{err.where or base_path} (the scenario of {path})"
        ) from None
    for key, values in data.grid.items():
        _check_key(key, values, "grid", where=where)
        for i, value in enumerate(values):
            for j in range(i):
                if values[j] == value:
                    raise InputError(
                        f'grid."{key}"[{i}]', value, f"distinct values (the same as [{j}])", where=where
                    )
    for key, value in data.set.items():
        _check_key(key, value, "set", where=where)
        if key in data.grid:
            raise InputError(f'set."{key}"', value, "a key that [grid] does not sweep", where=where)
    keys = tuple(data.grid)
    count = math.prod(len(v) for v in data.grid.values())
    if count > MAX_RUNS:
        raise InputError("grid", f"{count} runs", f"at most {MAX_RUNS} grid points", where=where)
    runs = []
    for index, combo in enumerate(itertools.product(*(data.grid[k] for k in keys))):
        point = dict(zip(keys, combo, strict=True))
        changes = {**data.set, **point}
        digest = hashlib.sha1(json.dumps(changes, sort_keys=True).encode()).hexdigest()[:8]
        try:
            base.with_changes(changes)  # validate every run before any starts
        except InputError as err:
            raise _point_error(
                err, point, data.set, where=f"{path}, run {index:04d} of {count} ({point})"
            ) from None
        runs.append(SweepRun(run_id=f"{index:04d}_{digest}", changes=changes))
    return Sweep(name=data.name or path.stem, base=base, runs=tuple(runs), grid_keys=keys)


def _point_error(err: InputError, point: dict[str, Any], fixed: dict[str, Any], *, where: str) -> InputError:
    """A grid point's scenario error, named on the sweep key that set the bad value if one did."""
    for table, keys in (("grid", point), ("set", fixed)):
        for key in keys:
            if err.field == key or err.field.startswith((key + "[", key + ".", key + " ")):
                return InputError(f'{table}."{key}"', err.value, err.allowed, where=where)
    return InputError(err.field, err.value, err.allowed, where=where)


def _run_one(base_path: str, changes: dict[str, Any], out: str) -> dict[str, Any]:
    """Worker: one run in its own process (MuJoCo callbacks are process-global)."""
    from washsim3d.experiment import run_scenario

    scenario = load_scenario(base_path).with_changes(changes)
    try:
        return run_scenario(scenario, Path(out), force=True)
    except SimulationDiverged as err:
        return {"status": "diverged", "time_s": err.time_s, "cause": err.cause}


def finished_summary(run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / "summary.json"
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:  # never half-written (atomic), but be safe
        return None


def write_results(out: Path, sweep: Sweep, summaries: dict[str, dict[str, Any]]) -> Path:
    """results.csv: one row per run (grid values, status, metrics), atomically replaced."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["run_id", *sweep.grid_keys, "status", *RESULT_KEYS])
    for run in sweep.runs:
        summary = summaries.get(run.run_id)
        if summary is None:
            continue
        status = summary.get("status", "ok")
        metrics = [summary.get(k) if status == "ok" else None for k in RESULT_KEYS]
        writer.writerow(
            [
                run.run_id,
                *(run.changes[k] for k in sweep.grid_keys),
                status,
                *("" if m is None else m for m in metrics),
            ]
        )
    path = out / "results.csv"
    write_text(path, buffer.getvalue())
    return path


def run_sweep(
    sweep_path: str | Path,
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_done: Callable[[str, dict[str, Any]], None] | None = None,
) -> Path:
    """Run every missing grid point; returns results.csv."""
    sweep = load_sweep(sweep_path)
    base_path = str(sweep.base.path)
    out.mkdir(parents=True, exist_ok=True)
    summaries: dict[str, dict[str, Any]] = {}
    todo = []
    for run in sweep.runs:
        summary = finished_summary(out / run.run_id)
        if summary is not None and summary.get("status") in ("ok", "diverged"):
            summaries[run.run_id] = summary
        else:
            todo.append(run)
    write_results(out, sweep, summaries)
    for run_id, summary in _execute(todo, base_path, out, workers=workers, scheduler=scheduler):
        summaries[run_id] = summary
        write_results(out, sweep, summaries)
        if on_done is not None:
            on_done(run_id, summary)
    return out / "results.csv"


def _execute(
    todo: list[SweepRun], base_path: str, out: Path, *, workers: int | None, scheduler: str | None
) -> Iterable[tuple[str, dict[str, Any]]]:
    if not todo:
        return
    if scheduler is not None:
        try:
            from dask.distributed import Client
            from dask.distributed import as_completed as dask_completed
        except ImportError:
            raise InputError(
                "--scheduler",
                scheduler,
                "an address usable with the 'dask' extra installed (pip install -e '.[dask]')",
            ) from None
        with Client(scheduler) as client:
            futures = {
                client.submit(_run_one, base_path, r.changes, str(out / r.run_id), pure=False): r.run_id
                for r in todo
            }
            for future in dask_completed(futures):
                yield futures[future], future.result()
        return
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        for run in todo:
            yield run.run_id, _run_one(base_path, run.changes, str(out / run.run_id))
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_run_one, base_path, r.changes, str(out / r.run_id)): r.run_id for r in todo}
        for future in as_completed(futures):
            yield futures[future], future.result()
