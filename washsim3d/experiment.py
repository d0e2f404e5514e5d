"""Run a scenario headless: the machine, its baseline (no unbalance), metrics, run directory.

Run directory, by the ``status`` of its ``summary.json``:

- ``"ok"``: ``scenario.toml`` (the scenario as run, program inline: re-running it gives the
  same numbers), ``summary.json`` (metrics), ``trajectory.npz`` and
  ``baseline_trajectory.npz`` (named signals with units; with ``outputs.trajectory``),
  ``recording.rrd`` (Rerun; with ``outputs.recording``).
- ``"diverged"``: ``scenario.toml`` and ``summary.json`` with the stage ("machine" or
  "baseline"), the time, the cause and the last good state (time, qpos, qvel); no metrics.
- ``"interrupted"`` (Ctrl-C or SIGTERM): ``scenario.toml``, ``summary.json`` with the stage
  ("machine", "baseline", or "outputs" while the results were being written) and the time
  reached, and what was recorded: ``partial_trajectory.npz`` (the machine, up to that time)
  and, from the baseline stage on, ``partial_baseline_trajectory.npz``; no metrics.
- no ``summary.json``: nothing finished (a new directory, or a process killed outright).

A directory holding an "ok" run is only replaced with ``force``; any other is simply run
again (this is how an interrupted run resumes; a diverged one diverges again unless its
scenario changed). Bad input never touches the directory: the simulations (model,
controller design) are built before anything is written, and nothing is written while they
run. The new run's files (and summary) are written under temporary names beside the old
ones; only then is the old run replaced, by a few renames with SIGINT/SIGTERM held: the old
summary removed first, the new one renamed in last. So a kill at any moment, SIGKILL
included, leaves the old run whole, the new one whole, or (killed within those renames) no
summary, never a summary beside another run's files. With ``force`` on an "ok" directory
the old run is kept until the new one is finished ("ok" or "diverged": both replace it); an
interruption keeps it and writes nothing (RunInterrupted says so).
"""

from __future__ import annotations

import json
import math
import os
import signal
import threading
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import tomli_w

from washsim3d import __version__, metrics
from washsim3d.errors import InputError, SimulationDiverged, SimulationInterrupted
from washsim3d.params import to_dict
from washsim3d.scenario import Scenario
from washsim3d.simulation import Simulation
from washsim3d.trajectory import Trajectory

SUMMARY = "summary.json"
RUN_FILES = (
    "scenario.toml",
    "trajectory.npz",
    "baseline_trajectory.npz",
    "recording.rrd",
    "partial_trajectory.npz",
    "partial_baseline_trajectory.npz",
)
"""Every file a run directory may hold beside summary.json (a new run removes the others)."""

Writer = Callable[[Path], None]


class _Interrupt:
    """The SIGINT and SIGTERM handler of the CLI and the sweep workers (``interrupt``): a
    KeyboardInterrupt now, as Python's own SIGINT handler, and again at the next progress
    report of a run (about every simulated second) should a C callback swallow it (numba,
    compiling the control callback, reports an exception raised in its ctypes callbacks and
    goes on). :func:`run_scenario` clears it when it handles the interruption."""

    pending = False

    def __call__(self, signum: int = signal.SIGINT, frame: object = None) -> None:
        self.pending = True
        raise KeyboardInterrupt

    def check(self) -> None:
        if self.pending:
            raise KeyboardInterrupt

    def clear(self) -> None:
        self.pending = False

    def quiet(self, hook: Callable[[Any], None]) -> Callable[[Any], None]:
        """A ``sys.unraisablehook``: ``hook``, less the KeyboardInterrupt a C callback swallowed
        (and printed as "Exception ignored ...") while an interruption is pending."""

        def quiet(unraisable: Any) -> None:
            if not (self.pending and isinstance(unraisable.exc_value, KeyboardInterrupt)):
                hook(unraisable)

        return quiet


interrupt = _Interrupt()


class RunInterrupted(SimulationInterrupted):
    """Ctrl-C or SIGTERM stopped :func:`run_scenario`.

    ``stage``: "setup" (before the simulation started), "machine", "baseline" or "outputs";
    ``marked``: whether ``run_dir`` now says status "interrupted" (False: it was left as it
    was: before the start, or the finished run a ``force`` re-run would have replaced).
    """

    def __init__(
        self, time_s: float, partial: object, *, stage: str, run_dir: Path, marked: bool, kept: bool
    ) -> None:
        super().__init__(time_s, partial)
        self.stage = stage
        self.run_dir = run_dir
        self.marked = marked
        if marked:
            outcome = f"{run_dir} marked interrupted; run the same command again to redo the run"
        elif kept:
            outcome = f"{run_dir} still holds its finished run (--force replaces it when a new run completes)"
        else:
            outcome = f"{run_dir} unchanged"
        self.args = (f"interrupted at t = {time_s:.2f} s ({stage} stage): {outcome}",)


def run_status(out: Path) -> str | None:
    """The status of the run in ``out`` ("ok", "diverged", "interrupted"); None when it has
    no readable summary. A summary without a status (written before statuses) is "ok"."""
    try:
        summary = json.loads((out / SUMMARY).read_text())
    except (OSError, ValueError):  # missing, or not JSON (never half-written: atomic)
        return None
    return summary.get("status", "ok") if isinstance(summary, dict) else None


def prepare_run_dir(out: Path, *, force: bool) -> str | None:
    """Refuse to replace a finished ("ok") run unless ``force``; returns the current status."""
    status = run_status(out)
    if status == "ok" and not force:
        raise InputError(
            "--out",
            str(out),
            "a new run directory (this one holds a finished run; pass --force to overwrite)",
        )
    return status


def make_simulation(scenario: Scenario, *, unbalance: bool = True) -> Simulation:
    """The scenario's machine (or its baseline, ``unbalance=False``) ready to run its program.

    The controller is the scenario's ``[controller]`` (:meth:`Scenario.controller`: designed
    on the machine's SDOF reduction, the same design for the baseline); a passive one is
    no controller at all (the same physics, without a call every step).
    """
    params = scenario.params
    if not unbalance:
        params = replace(params, load=replace(params.load, unbalance_mass=0.0))
    kind, controller = scenario.kind, scenario.controller()
    return Simulation(
        params,
        program=scenario.program,
        controller=None if kind.passive else controller,
        volts=controller.volts if kind.constant_voltage else 0.0,  # type: ignore[attr-defined]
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
    summary.update(metrics.walk_metrics(trajectory))
    summary.update(metrics.force_metrics(trajectory, params))
    summary.update(metrics.vibration_metrics(trajectory, params))
    summary.update(metrics.sdof_comparison(trajectory, params))
    if baseline is not None:
        base = metrics.walk_metrics(baseline)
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

    ``force`` is needed only to replace an "ok" run; a directory whose run diverged or was
    interrupted, or that has no summary, is run again. A diverging simulation writes status
    "diverged" (time, cause, last good state, no metrics) and re-raises
    :class:`SimulationDiverged`; Ctrl-C or SIGTERM (a KeyboardInterrupt) writes status
    "interrupted" with the partial trajectory and raises :class:`RunInterrupted`. See the
    module docstring for the files and the order in which they are written.
    """
    previous = prepare_run_dir(out, force=force)
    head = {"scenario": scenario.name, "washsim3d_version": __version__}
    try:  # bad input fails here, before the directory is touched
        interrupt.check()
        scenario_text = tomli_w.dumps(scenario.as_run())
        sim = make_simulation(scenario)
        base_sim = make_simulation(scenario, unbalance=False) if scenario.data.run.baseline else None
    except KeyboardInterrupt:
        interrupt.clear()
        raise RunInterrupted(0.0, None, stage="setup", run_dir=out, marked=False, kept=False) from None
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Writer] = {"scenario.toml": lambda tmp: tmp.write_text(scenario_text)}

    def report(stage: str) -> Callable[[float], None]:
        def tick(t: float) -> None:
            interrupt.check()
            if progress is not None:
                progress(stage, t)

        return tick

    stage, trajectory, baseline = "machine", None, None
    try:
        trajectory = sim.run(scenario.duration_s, progress=report("machine"))
        if base_sim is not None:
            stage = "baseline"
            baseline = base_sim.run(scenario.duration_s, progress=report("baseline"))
        stage = "outputs"
        summary = summarise(scenario, sim, trajectory, baseline)
        outputs = scenario.data.outputs
        if outputs.trajectory:
            files["trajectory.npz"] = trajectory.save
            if baseline is not None:
                files["baseline_trajectory.npz"] = baseline.save
        if outputs.recording:
            writer = recording_writer(scenario, sim, trajectory)
            summary["recording"] = None if writer is None else str(out / "recording.rrd")
            if writer is not None:
                files["recording.rrd"] = writer
        summary = _finite(summary)
        staged = _stage(out, files, summary)
    except SimulationDiverged as err:
        summary = {
            "status": "diverged",
            **head,
            "stage": stage,
            "time_s": err.time_s,
            "cause": err.cause,
            "last_good_state": err.last_good_state,
        }
        _commit(out, files, _finite(summary))
        raise
    except (SimulationInterrupted, KeyboardInterrupt) as err:
        interrupt.clear()
        if isinstance(err, SimulationInterrupted):
            time_s, partial = err.time_s, err.partial
        else:  # outside the stepping loop: between the stages, or writing the results
            partial = None
            running = sim if stage == "machine" else base_sim if stage == "baseline" else None
            time_s = float(running.washer.data.time) if running is not None else scenario.duration_s
        raise _interrupted(out, files, head, previous, stage, time_s, partial, trajectory, baseline) from None
    _swap(out, staged)
    return summary


def _interrupted(
    out: Path,
    files: dict[str, Writer],
    head: dict[str, Any],
    previous: str | None,
    stage: str,
    time_s: float,
    partial: Trajectory | None,
    trajectory: Trajectory | None,
    baseline: Trajectory | None,
) -> RunInterrupted:
    """Mark ``out`` interrupted with what was recorded (not a finished run ``force`` would
    have replaced: that stays); returns the exception to raise."""
    if previous == "ok":
        return RunInterrupted(time_s, partial, stage=stage, run_dir=out, marked=False, kept=True)
    machine, base = (partial, None) if stage == "machine" else (trajectory, partial)
    if stage == "outputs":
        base = baseline
    files = {"scenario.toml": files["scenario.toml"]}
    if machine is not None:
        files["partial_trajectory.npz"] = machine.save
    if base is not None:
        files["partial_baseline_trajectory.npz"] = base.save
    summary = {
        "status": "interrupted",
        **head,
        "stage": stage,
        "time_s": time_s,
        "partial": [name for name in files if name.startswith("partial_")],
    }
    _commit(out, files, _finite(summary))
    return RunInterrupted(time_s, partial, stage=stage, run_dir=out, marked=True, kept=False)


# --- writing a run directory -----------------------------------------------------------------


def _stage(out: Path, files: dict[str, Writer], summary: dict[str, Any]) -> dict[str, Path]:
    """Write ``files`` and the summary under temporary names in ``out`` (the old run untouched)."""
    staged: dict[str, Path] = {}
    text = json.dumps(summary, indent=2)
    try:
        for name, write in {**files, SUMMARY: lambda tmp: tmp.write_text(text)}.items():
            tmp = out / f".{name}.{os.getpid()}.staged{Path(name).suffix}"
            staged[name] = tmp
            write(tmp)
    except BaseException:
        for tmp in staged.values():
            tmp.unlink(missing_ok=True)
        raise
    return staged


def _swap(out: Path, staged: dict[str, Path]) -> None:
    """Replace the run in ``out`` by the staged one: the old summary goes first, the new one
    comes last, with SIGINT and SIGTERM held (delivered after)."""
    with _HeldSignals():
        (out / SUMMARY).unlink(missing_ok=True)
        for name in RUN_FILES:
            if name not in staged:
                (out / name).unlink(missing_ok=True)
        for name, tmp in staged.items():
            if name != SUMMARY:
                os.replace(tmp, out / name)
        os.replace(staged[SUMMARY], out / SUMMARY)
    for left in out.glob(".*.staged*"):  # of an earlier process killed while staging
        left.unlink(missing_ok=True)


def _commit(out: Path, files: dict[str, Writer], summary: dict[str, Any]) -> None:
    _swap(out, _stage(out, files, summary))


class _HeldSignals:
    """SIGINT and SIGTERM recorded instead of handled, then delivered on exit (main thread
    only: Python runs signal handlers there, so another thread is never interrupted)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __enter__(self) -> _HeldSignals:
        self.caught: list[int] = []
        self.previous: dict[int, Any] = {}
        if threading.current_thread() is threading.main_thread():
            handlers = {s: signal.getsignal(s) for s in self.SIGNALS}
            if all(h is not None for h in handlers.values()):  # None: set outside Python, kept
                for s in self.SIGNALS:
                    self.previous[s] = signal.signal(s, lambda signum, frame: self.caught.append(signum))
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, tb: TracebackType | None
    ) -> None:
        for s, handler in self.previous.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(self.caught):
            signal.raise_signal(s)


def recording_writer(scenario: Scenario, sim: Simulation, trajectory: Trajectory) -> Writer | None:
    try:
        from viz.recording import write_recording
    except ImportError:  # the viz package is part of this repository; absent only in odd installs
        return None
    return lambda tmp: write_recording(
        tmp,
        trajectory,
        sim.model,
        application_id=f"washsim3d_{scenario.name}",
        params=scenario.params,
    )


def _finite(value: Any) -> Any:
    """JSON has no NaN: non-finite floats become None (arrays become lists)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
