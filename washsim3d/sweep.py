"""Sweeps: a grid of scenarios, run in processes (or on a Dask cluster), one results table.

Sweep file (TOML)::

    name = "walk_map"
    scenario = "walk_nominal.toml"          # relative to the sweep file
    [grid]                                  # scenario keys -> lists of values
    "load.unbalance_kg" = [0.5, 1.5, 3.5]
    "program.spin_rpm" = [600.0, 1000.0]
    [set]                                   # applied to every run
    "run.baseline" = false

Each run is a run directory ``<out>/<run id>``; ``results.csv`` has one row per run and
is rewritten atomically after every finished run. A sweep started again skips the runs
whose ``summary.json`` is complete, so an interrupted sweep resumes without redoing or
losing finished runs.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.files import read_toml, write_text
from washsim3d.scenario import Scenario, load_scenario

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


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every grid point is validated as a scenario up front."""
    path = Path(path)
    raw = read_toml(path, what="sweep")
    unknown = set(raw) - {"name", "description", "scenario", "grid", "set"}
    if unknown:
        key = sorted(unknown)[0]
        raise InputError(key, raw[key], "name, description, scenario, [grid] and [set]", where=str(path))
    if "scenario" not in raw:
        raise InputError(
            "scenario", None, "the base scenario file (relative to the sweep file)", where=str(path)
        )
    base = load_scenario(path.parent / raw["scenario"])
    grid = raw.get("grid", {})
    if not isinstance(grid, dict) or not grid:
        raise InputError("grid", grid, "a table of scenario keys to lists of values", where=str(path))
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"grid.{key}", values, "a non-empty list of values", where=str(path))
    fixed = raw.get("set", {})
    keys = tuple(grid)
    runs = []
    for index, combo in enumerate(itertools.product(*(grid[k] for k in keys))):
        changes = {**fixed, **dict(zip(keys, combo, strict=True))}
        digest = hashlib.sha1(json.dumps(changes, sort_keys=True).encode()).hexdigest()[:8]
        try:
            base.with_changes(changes)  # validate every run before any starts
        except InputError as err:
            raise InputError(
                err.field, err.value, err.allowed, where=f"{path} (run {index}: {changes})"
            ) from None
        runs.append(SweepRun(run_id=f"{index:04d}_{digest}", changes=changes))
    return Sweep(name=str(raw.get("name", path.stem)), base=base, runs=tuple(runs), grid_keys=keys)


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
