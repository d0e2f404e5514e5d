"""Run a scenario headless: the machine, its baseline (no unbalance), metrics, run directory.

The run directory's files and how a new run replaces an old one: :mod:`washsim3d.studies.rundir`.
A directory holding an "ok" run is only replaced with ``force``; any other is simply run
again (this is how an interrupted run resumes; a diverged one diverges again unless its
scenario changed). Bad input never touches the directory: the simulations (model,
controller design) are built before anything is written, and nothing is written while they
run. ``"interrupted"`` (Ctrl-C or SIGTERM) records the stage ("machine", "baseline", or
"outputs" while the results were being written), the time reached and the partial
trajectories; ``"diverged"`` the stage, the time, the cause and the last good state. With
``force`` on an "ok" directory the old run is kept until the new one is finished ("ok" or
"diverged": both replace it); an interruption keeps it and writes nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any, Protocol

import mujoco
import tomli_w

from washsim3d import __version__
from washsim3d.analysis import sections, signals
from washsim3d.control.design import controller_gains
from washsim3d.errors import SimulationDiverged, SimulationInterrupted
from washsim3d.inputs.scenario import Scenario
from washsim3d.quantities import to_dict
from washsim3d.sim.simulation import Simulation
from washsim3d.studies import rundir
from washsim3d.studies.interrupts import interrupt
from washsim3d.studies.provenance import provenance
from washsim3d.studies.rundir import DirLock, Writer, prepare_run_dir
from washsim3d.studies.summary_noise import tidy
from washsim3d.trajectory import Trajectory


class LiveView(Protocol):
    """A recording streamed while the machine runs (``run --view``: viz.live.LiveRecording):
    ``start(model)`` before the run, called as the run's observer (Simulation.run: with a
    function that gives the samples so far), ``finish(trajectory)`` after it. The baseline
    is not streamed."""

    def start(self, model: mujoco.MjModel) -> None: ...

    def __call__(self, samples: Callable[[], Trajectory]) -> None: ...

    def finish(self, trajectory: Trajectory) -> None: ...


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


def make_simulation(scenario: Scenario, *, unbalance: bool = True) -> Simulation:
    """The scenario's machine (or its baseline, ``unbalance=False``) ready to run its program.

    The controller is the scenario's ``[controller]`` (:meth:`Scenario.controller`: designed
    on the machine's SDOF reduction, the same design for the baseline); a passive one is
    no controller at all (the same physics, without a call every step).
    """
    params = scenario.params
    if not unbalance:
        params = replace(params, load=params.load.without_unbalance())
    kind, controller = scenario.kind, scenario.controller()
    return Simulation(
        params,
        program=scenario.program,
        controller=None if kind.passive else controller,
        volts=controller.volts if kind.constant_voltage else 0.0,  # type: ignore[attr-defined]
        sample_dt=scenario.data.run.sample_dt_s,
    )


def simulate_scenario(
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
    summary.update(sections.walk_metrics(trajectory))
    summary.update(signals.slip_onsets(trajectory))
    summary.update(sections.lift_off_metrics(trajectory, params))
    summary.update(sections.force_metrics(trajectory, params))
    summary.update(sections.vibration_metrics(trajectory, params))
    summary.update(sections.sdof_comparison(trajectory, params))
    summary.update(sections.energy_metrics(trajectory, params))
    if baseline is not None:
        base = sections.walk_metrics(baseline)
        summary["baseline_walk_m"] = base["walk_m"]
        summary["baseline_walk_yaw_rad"] = base["walk_yaw_rad"]
    else:
        summary["baseline_walk_m"] = None
    as_run = getattr(sim, "program_as_run", None) or scenario.program  # a supervisor may rewrite it
    strike_times = [strike["time_s"] for strike in sections.strikes(trajectory, params)]
    summary["walk_by_segment"] = sections.by_segment(trajectory, as_run, strike_times=strike_times)
    supervisor = getattr(sim, "supervisor", None)
    summary["supervisor"] = None if supervisor is None else supervisor.decision()
    summary.update(sections.unbalance_metrics(trajectory, params, summary["supervisor"]))
    hold = getattr(sim, "laundry_hold", None)
    if hold is not None and "unbalance" in summary:
        summary["unbalance"]["laundry_hold"] = hold.summary()
    # ranked by net walk (how far the segment carried the machine); by path (how much it slid
    # back and forth) beside it, as the two can differ (a ramp's stick-slip, a plateau's drift)
    summary["walked_most_in"] = max(summary["walk_by_segment"], key=lambda r: r["walk_m"], default=None)
    summary["slid_most_in"] = max(summary["walk_by_segment"], key=lambda r: r["path_m"], default=None)
    summary["sdof_vs_3d"] = sections.explain(summary)
    summary["sdof_params"] = to_dict(params.to_sdof(unbalance=sections.spin_unbalance(trajectory, params)))
    summary["controller"] = controller_record(scenario, sim)
    summary["provenance"] = provenance()
    return summary


def controller_record(scenario: Scenario, sim: Simulation) -> dict[str, Any]:
    """{kind, gains}: the controller kind and the values of its gains as run
    (:func:`~washsim3d.control.design.controller_gains`; none for ``passive``)."""
    kind = scenario.kind
    # a passive or constant-voltage run has no controller object in the loop: the scenario's
    controller = sim.controller if getattr(sim, "controller", None) is not None else scenario.controller()
    gains = {}
    for name in controller_gains(kind.name):
        value = getattr(controller, name)
        if isinstance(value, tuple):
            value = list(value)
        gains[name] = value.tolist() if hasattr(value, "tolist") else value  # JSON: arrays as lists
    return {"kind": kind.name, "gains": gains}


def run_scenario(
    scenario: Scenario,
    out: Path,
    *,
    force: bool = False,
    progress: Callable[[str, float], None] | None = None,
    live: LiveView | None = None,
) -> dict[str, Any]:
    """Run the scenario (and its baseline) and write the run directory; returns the summary.

    ``live``: stream the machine's run to it while it goes (:class:`LiveView`); the run and
    its files are the same without it.

    ``force`` is needed only to replace an "ok" run; a directory whose run diverged or was
    interrupted, or that has no summary, is run again. A diverging simulation writes status
    "diverged" (time, cause, last good state, no metrics) and re-raises
    :class:`SimulationDiverged`; Ctrl-C or SIGTERM (a KeyboardInterrupt) writes status
    "interrupted" with the partial trajectory and raises :class:`RunInterrupted`. See the
    module docstring for the files and the order in which they are written.
    """
    prepare_run_dir(out, force=force)  # a finished run refused before any work
    head = {"scenario": scenario.name, "washsim3d_version": __version__}
    try:  # bad input fails here, before the directory is touched
        interrupt.check()
        scenario_text = tomli_w.dumps(scenario.as_run())
        sim = make_simulation(scenario)
        base_sim = make_simulation(scenario, unbalance=False) if scenario.data.run.baseline else None
    except KeyboardInterrupt:
        interrupt.clear()
        raise RunInterrupted(0.0, None, stage="setup", run_dir=out, marked=False, kept=False) from None
    with DirLock(out):  # held from before the first write to after the last rename
        previous = prepare_run_dir(out, force=force)  # again: another process may have finished it
        return _run(scenario, out, sim, base_sim, scenario_text, head, previous, progress, live)


def _run(
    scenario: Scenario,
    out: Path,
    sim: Simulation,
    base_sim: Simulation | None,
    scenario_text: str,
    head: dict[str, Any],
    previous: str | None,
    progress: Callable[[str, float], None] | None,
    live: LiveView | None = None,
) -> dict[str, Any]:
    """The simulations of :func:`run_scenario`, in ``out`` (locked), and the commit."""
    files: dict[str, Writer] = {"scenario.toml": lambda tmp: tmp.write_text(scenario_text)}

    def report(stage: str) -> Callable[[float], None]:
        def tick(t: float) -> None:
            interrupt.check()
            if progress is not None:
                progress(stage, t)

        return tick

    stage, trajectory, baseline = "machine", None, None
    try:
        if live is None:
            trajectory = sim.run(scenario.duration_s, progress=report("machine"))
        else:
            live.start(sim.model)
            trajectory = sim.run(scenario.duration_s, progress=report("machine"), observer=live)
            live.finish(trajectory)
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
        # float noise out (washsim3d.studies.summary_noise); nothing else changes
        summary = tidy(rundir.finite(summary), step=scenario.data.physics.timestep_s)
        staged = rundir.stage(out, files, summary)
    except SimulationDiverged as err:
        summary = {
            "status": "diverged",
            **head,
            "stage": stage,
            "time_s": err.time_s,
            "cause": err.cause,
            "last_good_state": err.last_good_state,
        }
        rundir.commit(out, files, rundir.finite(summary))
        raise
    except BaseException as err:
        if not _is_interruption(err):
            raise
        interrupt.clear()
        if isinstance(err, SimulationInterrupted):
            time_s, partial = err.time_s, err.partial
        else:  # outside the stepping loop: between the stages, or writing the results
            partial = None
            running = sim if stage == "machine" else base_sim if stage == "baseline" else None
            time_s = float(running.washer.data.time) if running is not None else scenario.duration_s
        raise _interrupted(out, files, head, previous, stage, time_s, partial, trajectory, baseline) from None
    rundir.swap(out, staged)
    return summary


def _is_interruption(err: BaseException | None) -> bool:
    """Ctrl-C or SIGTERM: also where a library's cleanup raised its own error over the
    KeyboardInterrupt (numpy's savez closing its zip file: "Can't close the ZIP file while
    there is an open writing handle")."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, (SimulationInterrupted, KeyboardInterrupt)):
            return True
        seen.add(id(err))
        err = err.__context__
    return False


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
    rundir.commit(out, files, rundir.finite(summary))
    return RunInterrupted(time_s, partial, stage=stage, run_dir=out, marked=True, kept=False)


def recording_writer(scenario: Scenario, sim: Simulation, trajectory: Trajectory) -> Writer | None:
    try:
        from washsim3d.viz.recording import write_recording
    except ImportError:  # the viz package is part of this repository; absent only in odd installs
        return None
    return lambda tmp: write_recording(
        tmp,
        trajectory,
        sim.model,
        application_id=f"washsim3d_{scenario.name}",
        params=scenario.params,
        supervisor=None if getattr(sim, "supervisor", None) is None else sim.supervisor.decision(),
    )


def table(summary: dict[str, Any], *, scenario: Scenario, out: Path) -> list[str]:
    """The lines ``washsim3d run`` prints for a finished run's summary (mm, mrad, N, rpm, s)."""
    lines = _table(summary, scenario=scenario, out=out)
    load = summary.get("unbalance") or {}
    if load.get("load_model") == "laundry":  # its unbalance is an outcome: say what it came to
        held = (load.get("laundry_hold") or {}).get("holds", 0)
        spin, end = load["unbalance_spin_kg_m"], load["unbalance_end_kg_m"]
        axial = load["unbalance_end_axial_m"] * 1e3
        lines.insert(
            5,
            f"unbalance [kg m]        {spin:9.3f}   measured from the lumps, in the spin;"
            f" at the end {end:.3f} at x = {axial:.0f} mm ({held} lump holds)",
        )
    return lines


def _table(summary: dict[str, Any], *, scenario: Scenario, out: Path) -> list[str]:
    mm = 1e3
    return [
        f"{scenario.name}: {scenario.duration_s:g} s program, run directory {out}",
        f"walk [mm]               {summary['walk_m'] * mm:9.3f}   (baseline without unbalance: "
        + (
            f"{summary['baseline_walk_m'] * mm:.3f})"
            if summary["baseline_walk_m"] is not None
            else "not run)"
        ),
        f"walk yaw [mrad]         {summary['walk_yaw_rad'] * mm:9.3f}",
        f"max tub amplitude [mm]  {summary['max_tub_amplitude_m'] * mm:9.3f}   "
        f"min clearance [mm] {summary['min_clearance_m'] * mm:.1f}, strikes {summary['strike_count']}",
        f"max F_ver, F_hor [N]    {summary['max_f_ver_n']:9.1f} {summary['max_f_hor_n']:9.1f}   "
        + (
            "spin ratio (1x, same instant) none"
            if summary.get("f_hor_over_f_ver_spin") is None
            else f"spin ratio (1x, same instant) {summary['f_hor_over_f_ver_spin']:.2f} (thesis: 0.25)"
        ),
        "first slide [drum rpm]  "
        + ("none" if summary["first_slide_rpm"] is None else f"{summary['first_slide_rpm']:9.0f}")
        + "   SDOF (eq. 2.14): "
        + ("none" if summary["sdof_first_slide_rpm"] is None else f"{summary['sdof_first_slide_rpm']:.0f}")
        + ", dynamic: "
        + (
            "none"
            if summary.get("sdof_dynamic_first_slide_rpm") is None
            else f"{summary['sdof_dynamic_first_slide_rpm']:.0f}"
        ),
        "first slide [s]         "
        + (
            "none"
            if summary.get("first_slide_s") is None
            else f"{summary['first_slide_s']:9.2f}   (program speed "
            f"{summary['first_slide_program_rpm']:.0f} rpm)"
        ),
        "first yaw / transl. slip "
        + " / ".join(_onset_text(summary, f"first_{kind}_slip") for kind in ("yaw", "translational")),
        f"lift-off [s]            {summary['lift_off_s']:9.3f}   hop {summary.get('hop_s', 0.0):.3f}, "
        f"rocking {summary.get('rocking_s', 0.0):.3f}, chatter {summary.get('chatter_s', 0.0):.3f}",
        f"SDOF vs 3D              {summary['sdof_vs_3d']}",
        *segment_table(summary),
    ]


def segment_table(summary: dict[str, Any]) -> list[str]:
    """The printed per-segment table (net walk, path, yaw, strikes, peak F_ver; the drum's
    measured speeds) and which segment walked most, by net walk and, where another, by path."""
    rows = summary.get("walk_by_segment") or []
    if not rows:
        return []
    mm = 1e3
    lines = [
        "per program segment (drum speeds as measured; walk = net displacement, path = distance slid):",
        f"  {'#':>2} {'kind':<8} {'t [s]':>13} {'drum [rpm]':>11} {'walk [mm]':>10} {'path [mm]':>10}"
        f" {'yaw [mrad]':>10} {'strikes':>7} {'F_ver max [N]':>13}",
    ]
    for r in rows:
        f_ver = "" if r.get("max_f_ver_n") is None else f"{r['max_f_ver_n']:.1f}"
        lines.append(
            f"  {r['segment']:>2} {r['kind']:<8} {r['start_s']:6.1f}-{r['end_s']:<6.1f}"
            f" {r['speed_rpm_min']:5.0f}-{r['speed_rpm_max']:<5.0f} {r['walk_m'] * mm:10.3f}"
            f" {r['path_m'] * mm:10.3f} {r.get('yaw_rad', 0.0) * mm:10.1f} {r.get('strikes', 0):>7}"
            f" {f_ver:>13}"
        )
    most, slid = summary.get("walked_most_in"), summary.get("slid_most_in")
    if most is not None:
        line = (
            f"walked most in segment {most['segment']} ({most['kind']}, drum {most['speed_rpm_min']:.0f}-"
            f"{most['speed_rpm_max']:.0f} rpm): {most['walk_m'] * mm:.3g} mm net"
        )
        if slid is not None and slid["segment"] != most["segment"]:
            line += (
                f"; slid most in segment {slid['segment']} ({slid['kind']}):"
                f" {slid['path_m'] * mm:.3g} mm of path"
            )
        lines.append(line)
    return lines


def _onset_text(summary: dict[str, Any], prefix: str) -> str:
    """'none' or '<time> s (<program speed> rpm program)' of an onset in ``summary``."""
    if summary.get(f"{prefix}_s") is None:
        return "none"
    return f"{summary[f'{prefix}_s']:.2f} s (program speed {summary[f'{prefix}_program_rpm']:.0f} rpm)"
