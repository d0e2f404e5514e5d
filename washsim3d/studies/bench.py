"""``washsim3d bench``: what the full simulation costs next to the bare MuJoCo engine.

Everything is measured in one run, side by side, so a shared or noisy machine shifts
both sides alike (speed targets live here, never in timed unit tests):

- ``bare_us_per_step``: the compiled washer stepped by ``mujoco.rollout`` with no
  callback through the very motion of the full run (:class:`BareReplay`: its logged
  controls, from its own states);
- ``full_us_per_step``: the bench scenario as ``washsim3d run`` simulates it (two Spencer
  MR dampers, on-off skyhook, the PI drive, samples, walk metrics), construction excluded;
- ``ratio_full_over_bare``: median of ``repeats`` interleaved (full, bare) pairs, with
  min and max;
- ``realtime_factor``: simulated seconds per wall second of the full simulation;
- ``sweep_speedup``: an 8-run sweep's throughput on 2 workers over 1 worker;
- ``recording_overhead``: writing the Rerun recording over simulating the run;
- ``ensemble_cases_per_hour``: the held-out ensemble's first ``ENSEMBLE_CASES`` cases
  (passive) run by ``washsim3d evaluate --workers 2`` in a child process, wall clock from
  its start to its table (imports, worker start-up and the summaries included): what a
  user's controller evaluation gets through in an hour on this machine;
- ``case_*``: where one held-out case's time goes (:func:`case_profile`, in this process):
  its run's wall seconds, the share of them in ``mj_step`` (MuJoCo's own step timer: the
  physics and the element step), the rest of the run (the per-sample Python: watchdog,
  capture) and its summary; and ``mj_step``'s mean per stage, µs (MuJoCo's stage timers;
  ``other``: the control callback, sensors and energy);
- ``peak_rss_mb`` / ``recording_mb``: a ten-minute program run as ``washsim3d run`` in a
  child process (its peak resident memory from wait4, its recording's size).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import tomli_w
from mujoco import rollout

from washsim3d.inputs.ensemble import load_ensemble
from washsim3d.inputs.programs import EXPERIMENT_DIR
from washsim3d.inputs.scenario import Scenario, load_scenario, scenario_from_dict
from washsim3d.studies import experiment

EXPERIMENTS = EXPERIMENT_DIR  # shipped with the package
BENCH_SCENARIO = EXPERIMENTS / "bench.toml"
LONG_PROGRAM = EXPERIMENTS / "programs" / "ten_minutes.toml"
HELD_OUT = EXPERIMENTS / "ensembles" / "held_out.toml"
ENSEMBLE_CASES = 8
"""Cases of the held-out ensemble the cases-per-hour measurement runs (4 a worker)."""
PROFILE_CASE = 2
"""The held-out case :func:`case_profile` splits (c002, the 68 s program), as issue 23 timed it."""
STAGES = ("POSITION", "VELOCITY", "ACTUATION", "CONSTRAINT", "ADVANCE")
"""mj_step's stages with a MuJoCo timer of their own (mjtTimer), in the order it runs them."""
TARGETS = {
    "ratio_full_over_bare": ("<=", 1.3),
    "sweep_speedup": (">=", 1.8),
    "recording_overhead": ("<=", 0.1),
    "recording_mb": ("<=", 50.0),
    "peak_rss_mb": ("<=", 500.0),
}
"""Issue 6's targets on this machine (2 cores)."""


def _full_run(scenario: Scenario) -> tuple[float, float, Any]:
    """(seconds simulating + metrics, seconds simulating, (sim, trajectory))."""
    sim = experiment.make_simulation(scenario)
    start = time.perf_counter()
    trajectory = sim.run(scenario.duration_s)
    simulated = time.perf_counter() - start
    experiment.summarise(scenario, sim, trajectory, None)
    return time.perf_counter() - start, simulated, (sim, trajectory)


REPLAY_CHUNK_S = 0.5
"""s: the bare replay runs in chunks this long, each from the full run's own state there."""


class BareReplay:
    """The full run's motion replayed by the bare engine: one full run logs the controls its
    callback set at every step and its state every REPLAY_CHUNK_S; ``mujoco.rollout``
    then steps the same model from those states with those controls and no callback. The
    motion is the very same (each chunk ends on the full run's next state, bit for bit:
    checked), so both sides step the same contacts."""

    def __init__(self, scenario: Scenario) -> None:
        sim = experiment.make_simulation(scenario)
        m, d = self.model, self.data = sim.model, sim.washer.data
        steps = int(round(scenario.duration_s / m.opt.timestep))
        self.chunk = int(round(REPLAY_CHUNK_S / m.opt.timestep))
        self.controls = sim.log_controls(steps)
        self.states, self.warmstarts = [self._state()], [d.qacc_warmstart.copy()]

        def grab(_: float) -> None:
            self.states.append(self._state())
            self.warmstarts.append(d.qacc_warmstart.copy())

        sim.run(scenario.duration_s, progress=grab, progress_every_s=REPLAY_CHUNK_S)
        self.steps = self.chunk * (len(self.states) - 1)
        self._data = mujoco.MjData(m)
        nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        self._out = np.empty((1, self.chunk, nstate))
        self._sensors = np.empty((1, self.chunk, m.nsensordata))

    def _state(self) -> np.ndarray:
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        return state

    def run(self) -> float:
        """Seconds the bare engine takes for the whole replay (state copies excluded)."""
        assert mujoco.get_mjcb_control() is None
        total = 0.0
        for k in range(len(self.states) - 1):
            controls = self.controls[k * self.chunk : (k + 1) * self.chunk][None]
            start = time.perf_counter()
            rollout.rollout(
                self.model,
                self._data,
                self.states[k],
                controls,
                initial_warmstart=self.warmstarts[k],
                state=self._out,
                sensordata=self._sensors,
            )
            total += time.perf_counter() - start
            if not np.array_equal(self._out[0, -1], self.states[k + 1]):
                raise RuntimeError(f"bare replay left the full run's motion in chunk {k}")
        return total


def step_costs(scenario: Scenario, *, repeats: int) -> dict[str, Any]:
    steps = int(round(scenario.duration_s / scenario.params.physics.timestep))
    _full_run(scenario)  # warm-up: numba's cache, MuJoCo's and the OS's
    replay = BareReplay(scenario)
    full, bare, simulated = [], [], []
    for _ in range(repeats):  # interleaved: drift in the machine's load hits both sides
        total, sim_only, last = _full_run(scenario)
        full.append(total / steps * 1e6)
        simulated.append(sim_only)
        bare.append(replay.run() / replay.steps * 1e6)
    ratios = [f / b for f, b in zip(full, bare, strict=True)]
    sim, trajectory = last
    return {
        "scenario": scenario.name,
        "steps": steps,
        "repeats": repeats,
        "bare_us_per_step": statistics.median(bare),
        "full_us_per_step": statistics.median(full),
        "ratio_full_over_bare": statistics.median(ratios),
        "ratio_min": min(ratios),
        "ratio_max": max(ratios),
        "realtime_factor": scenario.duration_s / statistics.median(simulated),
        "_last": (sim, trajectory, statistics.median(simulated)),
    }


def recording_overhead(scenario: Scenario, sim: Any, trajectory: Any, simulated_s: float) -> float:
    import washsim3d.viz.recording  # noqa: F401  (importing rerun, ~1 s, is once a process, not per recording)

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        experiment.recording_writer(scenario, sim, trajectory)(Path(tmp) / "recording.rrd")
        return (time.perf_counter() - start) / simulated_s


def _write_scenario(
    scenario: Scenario, path: Path, *, run: dict[str, Any], program: dict[str, Any] | None = None
) -> Path:
    """The scenario as run with some [run] keys (and the [program]) replaced, as a file."""
    data = scenario.as_run()
    data["run"] = {**data.get("run", {}), **run}
    if program is not None:
        data["program"] = program
    scenario_from_dict(data, where=str(path), base_dir=path.parent)  # valid before it is used
    path.write_text(tomli_w.dumps(data))
    return path


def sweep_speedup(scenario: Scenario, *, runs: int = 8, duration_s: float = 40.0) -> dict[str, float]:
    """Wall time of the same ``runs``-point sweep on 1 and on 2 workers."""
    from washsim3d.studies.sweep import run_sweep

    seconds = {}
    with tempfile.TemporaryDirectory() as tmp:
        base = _write_scenario(scenario, Path(tmp) / "base.toml", run={"duration_s": duration_s})
        unbalances = [round(1.0 + 0.25 * i, 2) for i in range(runs)]
        (Path(tmp) / "sweep.toml").write_text(
            tomli_w.dumps({"name": "bench", "scenario": base.name, "grid": {"load.unbalance_kg": unbalances}})
        )
        for workers in (1, 2):
            start = time.perf_counter()
            run_sweep(Path(tmp) / "sweep.toml", Path(tmp) / f"out{workers}", workers=workers)
            seconds[workers] = time.perf_counter() - start
    return {
        "sweep_runs": runs,
        "sweep_run_duration_s": duration_s,
        "sweep_1_worker_s": seconds[1],
        "sweep_2_workers_s": seconds[2],
        "sweep_speedup": seconds[1] / seconds[2],
    }


def ensemble_throughput(*, cases: int = ENSEMBLE_CASES, workers: int = 2) -> dict[str, float]:
    """Held-out ensemble cases an hour: ``washsim3d evaluate`` on its first ``cases`` cases
    (passive, ``workers`` processes) in a child process, timed from start to exit."""
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "washsim3d", "evaluate", "--controllers", "passive"]
        command += ["--ensemble", str(HELD_OUT), "--cases", str(cases), "--workers", str(workers)]
        command += ["--out", f"{tmp}/evaluate", "--json"]
        start = time.perf_counter()
        child = subprocess.run(command, capture_output=True, text=True)
        seconds = time.perf_counter() - start
        if child.returncode != 0:
            raise RuntimeError(f"the ensemble evaluation failed: {child.stderr[-2000:]}")
    return {
        "ensemble_cases": cases,
        "ensemble_workers": workers,
        "ensemble_wall_s": seconds,
        "ensemble_cases_per_hour": cases / seconds * 3600.0,
    }


def case_profile(*, case: int = PROFILE_CASE, duration_s: float | None = None) -> dict[str, Any]:
    """Where one held-out case's time goes (passive, in this process): see the module doc
    (``duration_s``: only its first seconds, for a smoke test)."""
    ensemble = load_ensemble(HELD_OUT, cases=case + 1)
    scenario = ensemble.scenario(ensemble.cases[case])
    sim = experiment.make_simulation(scenario)
    timers = sim.washer.data.timer

    def seconds(name: str) -> float:
        return float(timers[getattr(mujoco.mjtTimer, f"mjTIMER_{name}")].duration)

    before = {name: seconds(name) for name in ("STEP", *STAGES)}
    steps0 = timers[mujoco.mjtTimer.mjTIMER_STEP].number
    start = time.perf_counter()
    trajectory = sim.run(duration_s)
    run_s = time.perf_counter() - start
    experiment.summarise(scenario, sim, trajectory, None)
    summary_s = time.perf_counter() - start - run_s
    spent = {name: seconds(name) - t0 for name, t0 in before.items()}
    steps = timers[mujoco.mjtTimer.mjTIMER_STEP].number - steps0
    stages = {name.lower(): spent[name] / steps * 1e6 for name in STAGES}
    stages["other"] = (spent["STEP"] - sum(spent[name] for name in STAGES)) / steps * 1e6
    total = run_s + summary_s
    return {
        "case": ensemble.cases[case].case_id,
        "case_s": total,
        "case_mj_step_share": spent["STEP"] / total,
        "case_sampling_share": (run_s - spent["STEP"]) / total,
        "case_summary_share": summary_s / total,
        "case_us_per_step": spent["STEP"] / steps * 1e6,
        "case_step_us_by_stage": stages,
    }


def long_run_memory(scenario: Scenario) -> dict[str, float]:
    """Peak RSS and recording size of a ten-minute program run by ``washsim3d run``."""
    with tempfile.TemporaryDirectory() as tmp:
        path = _write_scenario(
            scenario,
            Path(tmp) / "ten_minutes.toml",
            run={"baseline": False},
            program={"file": str(LONG_PROGRAM)},
        )
        child = subprocess.Popen(
            [sys.executable, "-m", "washsim3d", "run", str(path), "--out", f"{tmp}/run", "--json"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        _, status, usage = os.wait4(child.pid, 0)
        if status != 0:
            raise RuntimeError(f"the ten-minute run failed: {child.stderr.read().decode()[-2000:]}")
        recording = Path(tmp) / "run" / "recording.rrd"
        return {
            "long_run_s": 600.0,
            "peak_rss_mb": usage.ru_maxrss / 1024.0,  # Linux: kB
            "recording_mb": recording.stat().st_size / 1e6,
        }


def run_bench(
    *, repeats: int = 3, quick: bool = False, say: Callable[[str], None] = lambda s: None
) -> dict[str, Any]:
    scenario = load_scenario(BENCH_SCENARIO)
    if quick:  # a smoke run of the command: short, not for reporting
        scenario = scenario.with_changes({"run.duration_s": 10.0})
    say(f"step costs: {repeats} interleaved repeats of {scenario.duration_s:g} s ...")
    out = step_costs(scenario, repeats=repeats)
    sim, trajectory, simulated = out.pop("_last")
    say("recording overhead ...")
    out["recording_overhead"] = recording_overhead(scenario, sim, trajectory, simulated)
    if not quick:
        say("ten-minute program: memory and recording size ...")
        out.update(long_run_memory(scenario))
        say("sweep: 8 runs on 1 and on 2 workers ...")
        out.update(sweep_speedup(scenario))
        say(f"held-out ensemble: {ENSEMBLE_CASES} cases on 2 workers ...")
        out.update(ensemble_throughput())
        say(f"held-out case {PROFILE_CASE}: where its time goes ...")
        out.update(case_profile())
    out["targets_met"] = {
        key: (out[key] <= limit if op == "<=" else out[key] >= limit)
        for key, (op, limit) in TARGETS.items()
        if key in out
    }
    out["machine"] = f"{os.cpu_count()} cores, mujoco {mujoco.__version__}"
    return out


def table(result: dict[str, Any]) -> list[str]:
    rows = [
        f"washsim3d bench: scenario {result['scenario']}, {result['steps']} steps, "
        f"{result['repeats']} interleaved repeats ({result['machine']})",
        f"bare_us_per_step       {result['bare_us_per_step']:8.2f}",
        f"full_us_per_step       {result['full_us_per_step']:8.2f}",
        f"ratio_full_over_bare   {result['ratio_full_over_bare']:8.3f}   "
        f"(min {result['ratio_min']:.3f}, max {result['ratio_max']:.3f}; target <= 1.3)",
        f"realtime_factor        {result['realtime_factor']:8.1f}",
        f"recording_overhead     {result['recording_overhead']:8.3f}   (target <= 0.1)",
    ]
    if "sweep_speedup" in result:
        rows += [
            f"sweep_speedup          {result['sweep_speedup']:8.2f}   (8 runs: 1 worker "
            f"{result['sweep_1_worker_s']:.1f} s, 2 workers {result['sweep_2_workers_s']:.1f} s; "
            "target >= 1.8)",
            f"peak_rss_mb            {result['peak_rss_mb']:8.1f}   (10-minute program; target <= 500)",
            f"recording_mb           {result['recording_mb']:8.1f}   (10-minute program; target <= 50)",
            f"ensemble_cases_per_hour {result['ensemble_cases_per_hour']:7.0f}   (held-out, "
            f"{result['ensemble_cases']} cases on {result['ensemble_workers']} workers in "
            f"{result['ensemble_wall_s']:.1f} s)",
            f"case_s                 {result['case_s']:8.2f}   (held-out {result['case']}: mj_step "
            f"{result['case_mj_step_share']:.0%}, per-sample Python {result['case_sampling_share']:.0%}, "
            f"summary {result['case_summary_share']:.0%})",
            f"case_us_per_step       {result['case_us_per_step']:8.2f}   ("
            + ", ".join(f"{k} {v:.1f}" for k, v in result["case_step_us_by_stage"].items())
            + ")",
        ]
    missed = [k for k, ok in result["targets_met"].items() if not ok]
    rows.append("targets: all met" if not missed else "targets missed: " + ", ".join(missed))
    return rows
