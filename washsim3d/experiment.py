"""Run a scenario headless: the machine, its baseline (no unbalance), metrics, run directory.

Run directory: ``scenario.toml`` (the scenario as run, program inline: re-running it gives
the same numbers), ``summary.json``, ``trajectory.npz`` and ``baseline_trajectory.npz``
(named signals with units), ``recording.rrd`` (Rerun). Files are written under a
temporary name and renamed, so an interrupted run never leaves half a file.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from washsim3d import __version__, metrics
from washsim3d.controllers import ConstantVoltage, Passive
from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.files import atomic_write, write_text
from washsim3d.params import to_dict
from washsim3d.scenario import Scenario
from washsim3d.simulation import Simulation, Trajectory

SUMMARY = "summary.json"


def prepare_run_dir(out: Path, *, force: bool) -> None:
    """Refuse to overwrite a finished run unless ``force``."""
    if (out / SUMMARY).exists() and not force:
        raise InputError(
            "--out", str(out), "a new run directory (this one holds a run; pass --force to overwrite)"
        )
    out.mkdir(parents=True, exist_ok=True)


def make_simulation(scenario: Scenario, *, unbalance: bool = True) -> Simulation:
    """The scenario's machine (or its baseline, ``unbalance=False``) ready to run its program.

    The controller is the scenario's ``[controller]`` (:meth:`Scenario.controller`: designed
    on the machine's SDOF reduction, the same design for the baseline); a passive one is
    no controller at all (the same physics, without a call every step).
    """
    params = scenario.params
    if not unbalance:
        params = replace(params, load=replace(params.load, unbalance_mass=0.0))
    controller = scenario.controller()
    return Simulation(
        params,
        program=scenario.program,
        controller=None if isinstance(controller, Passive) else controller,
        volts=controller.volts if isinstance(controller, ConstantVoltage) else 0.0,
        sample_dt=scenario.data.run.sample_dt_s,
    )


def simulate(
    scenario: Scenario, *, unbalance: bool = True, progress: Callable[[float], None] | None = None
) -> tuple[Simulation, Trajectory]:
    """Run the scenario's machine (or its baseline) through its program (:func:`make_simulation`)."""
    sim = make_simulation(scenario, unbalance=unbalance)
    return sim, sim.run(scenario.duration_s, progress=progress)


def summarise(
    scenario: Scenario, sim: Simulation, trajectory: Trajectory, baseline: Trajectory | None
) -> dict[str, Any]:
    params = scenario.params
    summary: dict[str, Any] = {
        "status": "ok",
        "scenario": scenario.name,
        "washsim3d_version": __version__,
        "duration_s": float(trajectory["time"][-1]),
    }
    summary.update(metrics.walk_metrics(trajectory, sim.model, params))
    summary.update(metrics.force_metrics(trajectory, params))
    summary.update(metrics.vibration_metrics(trajectory, params))
    summary.update(metrics.sdof_comparison(trajectory, params))
    if baseline is not None:
        base = metrics.walk_metrics(baseline, sim.model, params)
        summary["baseline_walk_m"] = base["walk_m"]
        summary["baseline_walk_yaw_rad"] = base["walk_yaw_rad"]
    else:
        summary["baseline_walk_m"] = None
    summary["walk_by_segment"] = metrics.by_segment(trajectory, scenario.program)
    moving = max(summary["walk_by_segment"], key=lambda r: r["path_m"], default=None)
    summary["walked_most_in"] = moving
    summary["sdof_vs_3d"] = metrics.explain(summary)
    summary["sdof_params"] = to_dict(params.to_sdof())
    return summary


def run_scenario(
    scenario: Scenario,
    out: Path,
    *,
    force: bool = False,
    progress: Callable[[str, float], None] | None = None,
) -> dict[str, Any]:
    """Run the scenario (and its baseline) and write the run directory; returns the summary.

    A diverging simulation writes ``summary.json`` with status "diverged", the time and
    the cause, and no metrics.
    """
    prepare_run_dir(out, force=force)
    write_text(out / "scenario.toml", tomli_w.dumps(scenario.as_run()))
    (out / SUMMARY).unlink(missing_ok=True)

    def report(stage: str) -> Callable[[float], None] | None:
        return (lambda t: progress(stage, t)) if progress else None

    try:
        sim, trajectory = simulate(scenario, progress=report("machine"))
        baseline = None
        if scenario.data.run.baseline:
            _, baseline = simulate(scenario, unbalance=False, progress=report("baseline"))
    except SimulationDiverged as err:
        summary = {"status": "diverged", "scenario": scenario.name, "time_s": err.time_s, "cause": err.cause}
        write_text(out / SUMMARY, json.dumps(summary, indent=2))
        raise
    outputs = scenario.data.outputs
    if outputs.trajectory:
        atomic_write(out / "trajectory.npz", trajectory.save)
        if baseline is not None:
            atomic_write(out / "baseline_trajectory.npz", baseline.save)
    summary = summarise(scenario, sim, trajectory, baseline)
    if outputs.recording:
        summary["recording"] = _write_recording(out, scenario, sim, trajectory)
    summary = _finite(summary)
    write_text(out / SUMMARY, json.dumps(summary, indent=2))
    return summary


def _write_recording(out: Path, scenario: Scenario, sim: Simulation, trajectory: Trajectory) -> str | None:
    try:
        from viz.recording import write_recording
    except ImportError:  # the viz package is part of this repository; absent only in odd installs
        return None
    path = out / "recording.rrd"
    atomic_write(
        path,
        lambda tmp: write_recording(
            tmp,
            trajectory,
            sim.model,
            application_id=f"washsim3d_{scenario.name}",
            friction=scenario.params.floor.friction,
        ),
    )
    return str(path)


def _finite(value: Any) -> Any:
    """JSON has no NaN: non-finite floats become None."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
