"""Interruption (issue 7, part 3) and the run directory of a diverged run (part 2).

Ctrl-C or SIGTERM during a run or a sweep leaves every finished run whole, marks the one in
progress "interrupted" with its partial trajectory, and the next invocation resumes; a kill
at any moment (SIGKILL included) never leaves a half-written summary or results table.
"""

from __future__ import annotations

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import tomli_w

from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.inputs.scenario import scenario_from_dict
from washsim3d.studies import experiment, rundir
from washsim3d.studies.experiment import RunInterrupted, run_scenario
from washsim3d.trajectory import Trajectory

SCENARIO = {
    "name": "interrupt",
    "load": {"unbalance_kg": 3.5},
    "floor": {"mu": 0.3},
    "program": {
        "segment": [
            {"kind": "ramp", "to_rpm": 100.0, "duration_s": 1.0},
            {"kind": "hold", "speed_rpm": 100.0, "duration_s": 59.0},
        ]
    },
    "run": {"duration_s": 2.0, "baseline": True},
    "outputs": {"recording": False},
}
METRICS = ("walk_m", "max_f_ver_n", "max_tub_amplitude_m")


def _scenario(**run):
    data = json.loads(json.dumps(SCENARIO))
    data["run"].update(run)
    return scenario_from_dict(data, where="test", base_dir=None)


def _summary(run_dir: Path) -> dict:
    return json.loads((run_dir / "summary.json").read_text())


def _files(run_dir: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(run_dir.iterdir())}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (machine and baseline, 2 s)."""
    out = tmp_path_factory.mktemp("reference") / "run"
    return out, run_scenario(_scenario(), out)


# --- one run, in this process ----------------------------------------------------------------


@pytest.mark.parametrize("stage", ["machine", "baseline"])
def test_interrupted_run_is_marked_and_resumes_to_the_same_numbers(reference, tmp_path, stage):
    _, expected = reference
    out = tmp_path / "run"

    def progress(at: str, t: float) -> None:
        if at == stage and t >= 1.0:
            if stage == "machine":  # Ctrl-C as the terminal sends it
                signal.raise_signal(signal.SIGINT)
            raise KeyboardInterrupt  # (what the CLI's SIGTERM handler raises)

    with pytest.raises(RunInterrupted) as err:
        run_scenario(_scenario(), out, progress=progress)
    assert err.value.stage == stage and err.value.marked
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["stage"] == stage
    assert summary["time_s"] == pytest.approx(1.0, abs=0.02) == err.value.time_s
    assert not set(METRICS) & set(summary)
    assert not (out / "trajectory.npz").exists()
    names = {p.name for p in out.iterdir()}
    assert names == {"scenario.toml", "summary.json", *summary["partial"]}  # no temporary files left
    partial = Trajectory.load(out / summary["partial"][-1])
    assert partial["time"][-1] == summary["time_s"]  # the time reached
    assert partial.units["cabinet_position_m"] == "m"
    if stage == "baseline":  # the machine finished: its whole trajectory is kept too
        assert summary["partial"] == ["partial_trajectory.npz", "partial_baseline_trajectory.npz"]
        assert Trajectory.load(out / "partial_trajectory.npz")["time"][-1] == pytest.approx(2.0)
    # the next invocation resumes (no --force needed) to the numbers of an uninterrupted run
    again = run_scenario(_scenario(), out)
    assert again["status"] == "ok"
    for key in (*METRICS, "baseline_walk_m"):
        assert again[key] == expected[key]
    assert {p.name for p in out.iterdir()} == {
        "scenario.toml",
        "summary.json",
        "trajectory.npz",
        "baseline_trajectory.npz",
    }


def test_an_interrupted_or_failed_force_rerun_keeps_the_finished_run(reference, tmp_path, monkeypatch):
    import shutil

    out = tmp_path / "run"
    shutil.copytree(reference[0], out)
    before = _files(out)
    with pytest.raises(InputError, match="--force"):  # a finished run needs --force
        run_scenario(_scenario(), out)

    def progress(stage: str, t: float) -> None:
        if t >= 0.5:
            raise KeyboardInterrupt

    with pytest.raises(RunInterrupted, match="still holds its finished run") as err:
        run_scenario(_scenario(), out, force=True, progress=progress)
    assert not err.value.marked
    assert _files(out) == before

    # bad input found while building the model: nothing written either
    def refuse(scenario, *, unbalance=True):
        raise InputError("machine.set.x", 1.0, "something else")

    monkeypatch.setattr(experiment, "make_simulation", refuse)
    with pytest.raises(InputError):
        run_scenario(_scenario(), out, force=True)
    assert _files(out) == before


def test_a_signal_while_the_results_are_written_is_an_interruption(tmp_path, monkeypatch):
    # SIGTERM as numpy writes trajectory.npz (CI, 2026-12-24: a sweep's second worker): the
    # KeyboardInterrupt raised inside zipfile makes numpy's cleanup raise its own ValueError
    # ("Can't close the ZIP file ...") over it. The run is still an interruption: marked,
    # no temporary file left, resumed to an "ok" run; not a crash of the worker.
    import gc
    import zipfile

    from washsim3d.studies.interrupts import interrupt

    out = tmp_path / "run"
    real = zipfile._get_compressor

    calls = []

    def signalled(*args, **kwargs):
        calls.append(args)
        if len(calls) == 1:  # the signal arrives once; marking the run then writes as usual
            interrupt(signal.SIGTERM)  # what the handler does: pending, then KeyboardInterrupt
        return real(*args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(zipfile, "_get_compressor", signalled)
        with pytest.raises(RunInterrupted) as err:
            run_scenario(_scenario(duration_s=0.5, baseline=False), out)
    assert err.value.stage == "outputs" and err.value.marked
    assert not interrupt.pending  # handled: the next run is not stopped by it
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["stage"] == "outputs"
    # the machine's whole trajectory kept as partial; no temporary file left
    assert {p.name for p in out.iterdir()} == {"scenario.toml", "summary.json", "partial_trajectory.npz"}
    assert zipfile._get_compressor is real
    assert run_scenario(_scenario(duration_s=0.5, baseline=False), out)["status"] == "ok"
    del err  # its context holds numpy's abandoned zip file: collected here, not in a later test
    with monkeypatch.context() as patch:
        patch.setattr(sys, "unraisablehook", lambda unraisable: None)
        gc.collect()


def test_a_real_signal_while_a_trajectory_is_written_waits_for_the_file(tmp_path, monkeypatch):
    # The same moment with a real SIGTERM and the CLI's handler: the signal is held until
    # numpy has closed the zip file (rundir.stage), then interrupts. Nothing is printed as
    # "Exception ignored" when the abandoned zip file would be collected.
    import gc
    import zipfile

    from washsim3d.studies import interrupts

    out = tmp_path / "run"
    real, calls, ignored = zipfile._get_compressor, [], []

    def signalled(*args, **kwargs):
        calls.append(args)
        if len(calls) == 1:
            signal.raise_signal(signal.SIGTERM)
        return real(*args, **kwargs)

    gc.collect()  # garbage of earlier tests collected before the hook is watched
    monkeypatch.setattr(sys, "unraisablehook", ignored.append)
    with monkeypatch.context() as patch, interrupts.installed():
        patch.setattr(zipfile, "_get_compressor", signalled)
        with pytest.raises(RunInterrupted) as err:
            run_scenario(_scenario(duration_s=0.5, baseline=False), out)
        gc.collect()
    assert err.value.stage == "outputs" and err.value.marked
    assert len(calls) > 1  # the file was finished after the signal came
    assert not ignored
    assert {p.name for p in out.iterdir()} == {"scenario.toml", "summary.json", "partial_trajectory.npz"}


class _Killed(BaseException):
    """The process dying at this point (nothing after it runs)."""


def test_a_kill_at_any_step_of_the_commit_never_mixes_two_runs(reference, tmp_path, monkeypatch):
    # Replacing a finished run by a new one (--force), killed at each file operation in turn:
    # the directory holds the old run whole, the new one whole, or no summary (unfinished).
    import shutil

    old_out, _ = reference
    old = _files(old_out)
    new_scenario = _scenario(duration_s=0.5, baseline=False)  # other numbers, one file less
    seen = []
    real_replace, real_unlink = rundir.os.replace, Path.unlink
    for kill_at in range(12):
        out = tmp_path / f"run{kill_at}"
        shutil.copytree(old_out, out)
        count = {"n": 0, "kill_at": kill_at}

        def step(*args, real=None, count=count, **kwargs):
            if count["n"] == count["kill_at"]:
                raise _Killed
            count["n"] += 1
            return real(*args, **kwargs)

        with monkeypatch.context() as patch:
            patch.setattr(rundir.os, "replace", lambda *a, **k: step(*a, real=real_replace, **k))
            patch.setattr(Path, "unlink", lambda *a, **k: step(*a, real=real_unlink, **k))
            try:
                new = run_scenario(new_scenario, out, force=True)
            except _Killed:
                new = None
        files = {k: v for k, v in _files(out).items() if not k.startswith(".")}  # staged: hidden
        if "summary.json" not in files:
            seen.append("unfinished")  # the next run redoes it
            continue
        summary = json.loads(files["summary.json"])
        if files == old:
            assert new is None
            seen.append("old")
            continue
        assert summary["walk_m"] == new["walk_m"] != json.loads(old["summary.json"])["walk_m"]
        assert set(files) == {"scenario.toml", "summary.json", "trajectory.npz"}  # the old baseline gone
        assert Trajectory.load(out / "trajectory.npz")["time"][-1] == pytest.approx(0.5)
        assert kill_at >= count["n"]  # finished: every operation done
        break
    else:
        pytest.fail("the commit never finished")
    assert seen[0] == "old" and "unfinished" in seen  # the summary goes first


def test_diverged_run_keeps_the_last_good_state_and_is_no_result(tmp_path, monkeypatch):
    from washsim3d.studies.sweep import load_sweep, write_results
    from washsim3d.viz.figures import run_figures

    state = {"time_s": 0.4, "qpos": [0.0, 1.0, float("nan")], "qvel": [0.5, 0.25, 0.0]}

    def explode(self, duration_s=None, *, progress=None):
        err = SimulationDiverged(0.45, "MuJoCo warning mjWARN_BADQACC after this time")
        err.last_good_state = state
        raise err

    monkeypatch.setattr(experiment.Simulation, "run", explode)
    out = tmp_path / "boom"
    with pytest.raises(SimulationDiverged):
        run_scenario(_scenario(), out)
    summary = _summary(out)
    assert summary["status"] == "diverged" and summary["stage"] == "machine"
    assert summary["time_s"] == 0.45 and "BADQACC" in summary["cause"]
    assert summary["last_good_state"] == {"time_s": 0.4, "qpos": [0.0, 1.0, None], "qvel": [0.5, 0.25, 0.0]}
    assert not set(METRICS) & set(summary)
    assert {p.name for p in out.iterdir()} == {"scenario.toml", "summary.json"}
    with pytest.raises(SimulationDiverged):  # no --force needed: a diverged run is no result
        run_scenario(_scenario(), out)
    # no figure presents it
    with pytest.raises(InputError) as err:
        run_figures(out, tmp_path / "figures")
    assert str(out) in str(err.value) and "diverged" in str(err.value)
    assert not (tmp_path / "figures").exists()
    # nor a sweep row: the status and no metric values
    (tmp_path / "s.toml").write_text(tomli_w.dumps(SCENARIO))
    (tmp_path / "sweep.toml").write_text(
        'scenario = "s.toml"\n[grid]\n"load.unbalance_kg" = [1.0, 2.0, 3.0]\n'
    )
    sweep = load_sweep(tmp_path / "sweep.toml")
    ok = {"status": "ok", **dict.fromkeys(METRICS, 0.125)}
    ids = [r.run_id for r in sweep.runs]
    table = {ids[0]: ok, ids[1]: summary, ids[2]: {"status": "interrupted", "time_s": 1.0, "walk_m": 9.0}}
    rows = list(csv.DictReader(write_results(tmp_path, sweep, table).open()))
    assert [r["status"] for r in rows] == ["ok", "diverged", "interrupted"]
    assert rows[0]["walk_m"] == "0.125"
    for row in rows[1:]:
        assert all(row[k] == "" for k in METRICS)


def test_figures_refuse_an_interrupted_run(tmp_path):
    from washsim3d.viz.figures import run_figures

    def stop(stage: str, t: float) -> None:
        raise KeyboardInterrupt

    with pytest.raises(RunInterrupted):
        run_scenario(_scenario(), tmp_path, progress=stop)
    with pytest.raises(InputError, match="interrupted") as err:
        run_figures(tmp_path, tmp_path / "figures")
    assert str(tmp_path) in str(err.value)


# --- washsim3d run, in a subprocess --------------------------------------------------------------


def _default_signals() -> None:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_cli_run_stopped_by_a_signal_exits_130_with_one_line(tmp_path, sig):
    data = json.loads(json.dumps(SCENARIO))
    data["run"] = {"duration_s": 40.0, "baseline": True}  # far longer than the test waits
    scenario = tmp_path / "long.toml"
    scenario.write_text(tomli_w.dumps(data))
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "washsim3d", "run", str(scenario), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # the child starts with default dispositions, as from a shell: in the full suite some
        # earlier test leaves SIGINT ignored at the C level (invisible to signal.getsignal,
        # inherited through exec), and the CLI, like nohup, keeps an ignored SIGINT ignored
        preexec_fn=_default_signals,
    )
    deadline = time.monotonic() + 60
    while not out.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)  # the directory appears (locked) just before the simulation starts
    time.sleep(1.5)  # past the callback's compilation: stepping, well short of 40 s
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert stderr.startswith("washsim3d: interrupted at t = ") and str(out) in stderr
    assert stdout == ""
    summary = _summary(out)
    assert summary["status"] == "interrupted" and summary["stage"] == "machine"
    assert 0.0 < summary["time_s"] < 40.0
    assert Trajectory.load(out / "partial_trajectory.npz")["time"][-1] == summary["time_s"]


# --- sweeps ------------------------------------------------------------------------------------

SWEEP = """
name = "kill"
scenario = "scenario.toml"
[grid]
"load.unbalance_kg" = [0.5, 3.5]
"floor.mu" = [0.2, 0.3]
[set]
"run.duration_s" = 1.5
"run.baseline" = false
"outputs.recording" = false
"outputs.trajectory" = true
"""
RUNS = 4
STATUSES = ("ok", "diverged", "interrupted")


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "scenario.toml").write_text(tomli_w.dumps(SCENARIO))
    (folder / "kill_sweep.toml").write_text(SWEEP)
    return folder / "kill_sweep.toml"


def _sweep_command(sweep_file: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "washsim3d", "sweep", str(sweep_file), "--out", str(out), "--workers", "2"]


@dataclass
class Uninterrupted:
    results: str  # results.csv
    start_s: float  # until the sweep starts (results.csv written): Python, imports, validation
    total_s: float


@pytest.fixture(scope="module")
def uninterrupted(sweep_file):
    out = sweep_file.parent / "uninterrupted"
    t0 = time.monotonic()
    proc = subprocess.Popen(
        _sweep_command(sweep_file, out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    while proc.poll() is None and not (out / "results.csv").exists():
        time.sleep(0.01)
    start = time.monotonic() - t0
    _, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    return Uninterrupted((out / "results.csv").read_text(), start, time.monotonic() - t0)


def _check_consistent(out: Path) -> list[dict]:
    """Whatever moment the sweep was stopped at: every file whole, no result without its run."""
    if not out.exists():
        return []
    rows = list(csv.DictReader((out / "results.csv").open())) if (out / "results.csv").exists() else []
    runs = {}
    for run_dir in sorted(p for p in out.iterdir() if p.is_dir()):
        if not (run_dir / "summary.json").exists():
            assert not (run_dir / "trajectory.npz").exists()
            continue
        summary = _summary(run_dir)  # parses: never half-written
        assert summary["status"] in STATUSES
        runs[run_dir.name] = summary
        if summary["status"] == "ok":  # its trajectory is whole and of this run
            trajectory = Trajectory.load(run_dir / "trajectory.npz")
            assert trajectory["time"][-1] == pytest.approx(summary["duration_s"]) == pytest.approx(1.5)
            assert len(trajectory["time"]) == 151
        elif summary["status"] == "interrupted":
            assert not (run_dir / "trajectory.npz").exists()
            for name in summary["partial"]:
                assert Trajectory.load(run_dir / name)["time"][-1] <= summary["time_s"] + 1e-9
    assert len(rows) <= RUNS
    for row in rows:
        assert row["status"] in STATUSES
        if row["status"] == "ok":  # the table never claims a result the run directory lacks
            summary = runs[row["run_id"]]
            assert summary["status"] == "ok" and float(row["walk_m"]) == summary["walk_m"]
        else:
            assert row["walk_m"] == ""
    return rows


def _processes_of(out: Path) -> list[int]:
    """The processes (the sweep and its workers, orphaned or not) still working on ``out``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if str(out).encode() not in (entry / "cmdline").read_bytes():
                continue
            if (entry / "stat").read_text().rpartition(")")[2].split()[0] == "Z":
                continue  # exited, not yet reaped
        except OSError:
            continue
        found.append(int(entry.name))
    return found


def _wait_gone(out: Path, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while (left := _processes_of(out)) and time.monotonic() < deadline:
        time.sleep(0.05)
    for pid in left:  # should not happen; do not leave them running
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes still writing {out} {timeout} s after the kill"


KILLS = [
    pytest.param(signal.SIGKILL, 1, 1, id="SIGKILL"),
    pytest.param(signal.SIGTERM, 1, 1, id="SIGTERM"),
    pytest.param(signal.SIGKILL, 6, 2, id="SIGKILL-6-sweeps", marks=pytest.mark.slow),
    pytest.param(signal.SIGTERM, 6, 2, id="SIGTERM-6-sweeps", marks=pytest.mark.slow),
]
KILLS_PER_SWEEP = 3


@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc (Linux)")
@pytest.mark.parametrize(("sig", "sweeps", "seed"), KILLS)
def test_sweep_killed_at_random_moments_loses_nothing(sweep_file, uninterrupted, tmp_path, sig, sweeps, seed):
    # A 4-run sweep on 2 workers (5-7 s here), killed at moments drawn from a seeded RNG
    # (up to 3 times, started again after each kill); after every kill all files are whole
    # and consistent, and the sweep resumed to the end gives the uninterrupted table.
    # SIGKILL orphans the workers: the kernel sends them SIGTERM (PR_SET_PDEATHSIG) and they
    # mark their runs and exit. The slow variant repeats this on 6 new sweeps.
    rng = random.Random(seed * 100 + int(sig))
    for sweep in range(sweeps):
        out = tmp_path / f"sweep{sweep}"
        for _ in range(KILLS_PER_SWEEP):
            if _kill_once(sweep_file, out, sig, rng.random(), uninterrupted, tmp_path / "stderr.txt"):
                break  # it had finished before the kill
        done = subprocess.run(_sweep_command(sweep_file, out), capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        rows = _check_consistent(out)
        assert len(rows) == RUNS and all(r["status"] == "ok" for r in rows)
        assert (out / "results.csv").read_text() == uninterrupted.results


def _kill_once(
    sweep_file: Path, out: Path, sig: int, moment: float, uninterrupted: Uninterrupted, log: Path
) -> bool:
    """Start the sweep, send ``sig`` at ``moment`` (0-1) of its uninterrupted length, check
    the directory; True if the sweep was complete."""
    started = (out / "results.csv").stat().st_mtime_ns if (out / "results.csv").exists() else None
    with log.open("w") as err:
        proc = subprocess.Popen(_sweep_command(sweep_file, out), stdout=subprocess.DEVNULL, stderr=err)
    if sig == signal.SIGKILL:  # any moment, from the interpreter's start on
        time.sleep(0.2 + moment * uninterrupted.total_s)
    else:  # once the sweep has started (before, SIGTERM simply ends Python)
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            csv_file = out / "results.csv"
            if csv_file.exists() and csv_file.stat().st_mtime_ns != started:
                break
            time.sleep(0.01)
        time.sleep(moment * (uninterrupted.total_s - uninterrupted.start_s))
    proc.send_signal(sig)
    proc.wait(timeout=60)
    _wait_gone(out)
    rows = _check_consistent(out)
    complete = len(rows) == RUNS and all(r["status"] == "ok" for r in rows)
    if sig == signal.SIGTERM:  # 130 and one line; or the sweep had ended (-15: Python exiting)
        stderr = log.read_text()
        assert proc.returncode == 130 or (complete and proc.returncode in (0, -signal.SIGTERM)), stderr
        assert "Traceback" not in stderr
        if proc.returncode == 130:
            assert stderr.splitlines()[-1].startswith("washsim3d: ")
    return complete


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        try:
            if (
                entry.name.isdigit()
                and int((entry / "stat").read_text().rpartition(")")[2].split()[1]) == pid
            ):
                found.append(int(entry.name))
        except OSError:
            continue
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/cmdline").exists(), reason="needs /proc (Linux)")
def test_sweep_with_a_worker_killed_stops_cleanly_and_resumes(sweep_file, uninterrupted, tmp_path):
    # SIGKILL to one worker (as the out-of-memory killer would): the sweep stops the others
    # (their runs marked), exits 130 with one line, and resumes to the uninterrupted table.
    out = tmp_path / "sweep"
    log = tmp_path / "stderr.txt"
    with log.open("w") as err:
        proc = subprocess.Popen(_sweep_command(sweep_file, out), stdout=subprocess.DEVNULL, stderr=err)
    deadline = time.monotonic() + 60
    while not any(out.glob("*/")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)  # a run directory appears when its simulation starts
    workers = _children(proc.pid)
    assert workers
    os.kill(workers[0], signal.SIGKILL)
    proc.wait(timeout=60)
    _wait_gone(out)
    stderr = log.read_text()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "worker process died" in stderr.splitlines()[-1]
    _check_consistent(out)
    done = subprocess.run(_sweep_command(sweep_file, out), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "results.csv").read_text() == uninterrupted.results


@pytest.mark.parametrize("workers", [1, 2])
def test_sweep_stopped_in_process_resumes(sweep_file, uninterrupted, tmp_path, workers):
    # SIGTERM as the first run finishes: no run starts after it, the one still running (two
    # workers) is stopped and marked, SweepInterrupted says what was kept; then resume.
    from washsim3d.studies.sweep import SweepInterrupted, run_sweep

    out = tmp_path / "sweep"
    seen = []
    handlers = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)

    def on_done(run_id: str, summary: dict) -> None:
        seen.append(summary["status"])
        if len(seen) == 1:
            signal.raise_signal(signal.SIGTERM)

    with pytest.raises(SweepInterrupted, match="run the same command again to resume") as err:
        run_sweep(sweep_file, out, workers=workers, on_done=on_done)
    rows = _check_consistent(out)
    assert err.value.finished == sum(r["status"] == "ok" for r in rows) >= 1
    assert len(rows) <= workers and len(seen) == len(rows)
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == handlers  # put back
    redone = []
    run_sweep(sweep_file, out, workers=workers, on_done=lambda run_id, _: redone.append(run_id))
    assert len(redone) == RUNS - err.value.finished
    assert (out / "results.csv").read_text() == uninterrupted.results
