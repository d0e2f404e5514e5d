"""Issue 12, items 1-2: one process per run (or sweep) directory, and no traceback ever.

Several ``washsim3d run`` (or ``sweep``) processes on one directory: one runs, the others
exit 2 at once naming the lock; a killed holder's lock and staged leftovers are taken over
and removed by the next run. A path that is a file, a directory that cannot be written, a
full disk, a derived rule failing on an extreme ``--set`` value and an unexpected error
each give one line (exit 2, or 1 with a crash log), and leave the old run whole.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import tomli_w

from washsim3d import cli
from washsim3d.errors import InputError
from washsim3d.studies import rundir
from washsim3d.studies.rundir import DirectoryLocked, DirLock

SCENARIO = {
    "name": "locks",
    "load": {"unbalance_kg": 3.5},
    "floor": {"mu": 0.3},
    "program": {
        "segment": [
            {"kind": "ramp", "to_rpm": 100.0, "duration_s": 1.0},
            {"kind": "hold", "speed_rpm": 100.0, "duration_s": 59.0},
        ]
    },
    "run": {"duration_s": 0.5, "baseline": True},
    "outputs": {"recording": True, "trajectory": True},
}
WHOLE = {"scenario.toml", "summary.json", "trajectory.npz", "baseline_trajectory.npz", "recording.rrd"}


def _scenario_file(folder: Path, *, duration_s: float, name: str = "scenario.toml") -> Path:
    data = json.loads(json.dumps(SCENARIO))
    data["run"]["duration_s"] = duration_s
    path = folder / name
    path.write_text(tomli_w.dumps(data))
    return path


def _command(*args: str) -> list[str]:
    return [sys.executable, "-m", "washsim3d", *args]


def _one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def _no_leftovers(out: Path) -> None:
    assert not list(out.glob(rundir.STAGED)) and not (out / rundir.LOCK).exists()


# --- the lock itself, in this process -----------------------------------------------------------


def test_a_held_lock_is_refused_with_its_holder_and_released_without_a_trace(tmp_path):
    out = tmp_path / "run"
    with DirLock(out):
        assert f"pid {os.getpid()}" in (out / rundir.LOCK).read_text()
        with pytest.raises(DirectoryLocked) as err, DirLock(out):
            pass
        assert isinstance(err.value, InputError)
        assert str(out) in str(err.value) and f"pid {os.getpid()}" in str(err.value)
        assert "locked" in str(err.value)
    assert list(out.iterdir()) == []
    with DirLock(out):  # free again
        pass


def test_a_stale_lock_file_and_staged_leftovers_are_taken_over(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / rundir.LOCK).write_text("pid 999999 on nowhere\n")  # a dead holder: no flock held
    (out / ".summary.json.999999.staged.json").write_text("{}")
    (out / ".trajectory.npz.999999.staged.npz").write_bytes(b"x")
    (out / ".results.csv.999999.tmp.csv").write_text("run_id\n")
    with DirLock(out):
        assert f"pid {os.getpid()}" in (out / rundir.LOCK).read_text()
        assert [p.name for p in out.iterdir()] == [rundir.LOCK]
    _no_leftovers(out)


def test_held_signals_are_delivered_after_the_block():
    from washsim3d.studies.interrupts import held_signals

    seen = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    try:
        with held_signals():
            signal.raise_signal(signal.SIGTERM)
            assert seen == []
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, previous)


# --- washsim3d run processes on one directory -----------------------------------------------------


def test_four_runs_at_once_on_one_directory_one_runs_the_others_exit_2(tmp_path):
    scenario = _scenario_file(tmp_path, duration_s=3.0)
    out = tmp_path / "run"
    procs = [
        subprocess.Popen(
            _command("run", str(scenario), "--out", str(out)),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(4)
    ]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    codes = sorted(code for code, _, _ in results)
    assert codes == [0, 2, 2, 2], [r[2] for r in results]
    for code, _, stderr in results:
        if code == 2:
            line = _one_line(stderr)
            assert "locked" in line and str(out) in line and "pid " in line
    assert {p.name for p in out.iterdir()} == WHOLE
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["duration_s"] == pytest.approx(3.0)
    _no_leftovers(out)


def test_a_killed_holder_leaves_a_stale_lock_the_next_run_takes_over(tmp_path):
    long = _scenario_file(tmp_path, duration_s=40.0, name="long.toml")
    short = _scenario_file(tmp_path, duration_s=0.5)
    out = tmp_path / "run"
    proc = subprocess.Popen(_command("run", str(long), "--out", str(out)), stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (out / rundir.LOCK).exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert f"pid {proc.pid}" in (out / rundir.LOCK).read_text()  # stale: its holder is dead
    (out / f".summary.json.{proc.pid}.staged.json").write_text("{}")  # as if killed while staging
    done = subprocess.run(_command("run", str(short), "--out", str(out)), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert {p.name for p in out.iterdir()} == WHOLE
    _no_leftovers(out)


SWEEP = """
name = "locks"
scenario = "scenario.toml"
[grid]
"load.unbalance_kg" = [0.5, 3.5]
[set]
"run.duration_s" = 2.0
"run.baseline" = false
"outputs.recording" = false
"""


def test_two_sweeps_at_once_on_one_directory_one_runs_the_other_exits_2(tmp_path):
    _scenario_file(tmp_path, duration_s=1.0)
    sweep = tmp_path / "locks_sweep.toml"
    sweep.write_text(SWEEP)
    out = tmp_path / "sweep"
    command = _command("sweep", str(sweep), "--out", str(out), "--workers", "1")
    procs = [
        subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)
    ]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    assert sorted(code for code, _, _ in results) == [0, 2], [r[2] for r in results]
    line = _one_line(next(stderr for code, _, stderr in results if code == 2))
    assert "locked" in line and str(out) in line and "pid " in line
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",ok," in row for row in rows[1:])
    _no_leftovers(out)
    for run_dir in (p for p in out.iterdir() if p.is_dir()):
        _no_leftovers(run_dir)


# --- one line, never a traceback ----------------------------------------------------------------


def _main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    code = cli.main(list(args))
    return code, capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "sweep", "mr-loop", "figures"])
def test_out_that_is_a_file_exits_2_naming_it(tmp_path, capsys, command):
    scenario = _scenario_file(tmp_path, duration_s=0.5)
    (tmp_path / "locks_sweep.toml").write_text(SWEEP)
    target = tmp_path / "a_file"
    target.write_text("not a directory")
    args = {
        "run": ("run", str(scenario)),
        "sweep": ("sweep", str(tmp_path / "locks_sweep.toml")),
        "mr-loop": ("mr-loop", "--volts", "0"),
        "figures": ("figures",),
    }[command]
    code, stderr = _main(capsys, *args, "--out", str(target))
    assert code == cli.EXIT_INPUT
    line = _one_line(stderr)
    assert "--out" in line and str(target) in line and "file" in line
    assert target.read_text() == "not a directory"


def test_a_directory_that_cannot_be_written_exits_2(tmp_path, capsys, monkeypatch):
    scenario = _scenario_file(tmp_path, duration_s=0.5)
    out = tmp_path / "run"
    real_mkdir = Path.mkdir

    def refuse(self, *args, **kwargs):  # as for a user without write permission (tests may run as root)
        if self == out:
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real_mkdir(self, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", refuse)
    code, stderr = _main(capsys, "run", str(scenario), "--out", str(out))
    assert code == cli.EXIT_INPUT
    line = _one_line(stderr)
    assert "--out" in line and str(out) in line and "Permission denied" in line


def test_a_full_disk_while_writing_keeps_the_previous_run_and_gives_one_line(tmp_path, capsys, monkeypatch):
    scenario = _scenario_file(tmp_path, duration_s=0.5)
    out = tmp_path / "run"
    assert _main(capsys, "run", str(scenario), "--out", str(out))[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real_write = Path.write_text

    def full(self, *args, **kwargs):  # the summary is staged last: the other files are staged by then
        if ".summary.json." in self.name and ".staged" in self.name:
            raise OSError(errno.ENOSPC, "No space left on device", str(self))
        return real_write(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", full)
    code, stderr = _main(capsys, "run", str(scenario), "--out", str(out), "--force")
    assert code == cli.EXIT_CRASH
    line = _one_line(stderr)
    assert "No space left on device" in line and "crash-" in line
    after = {p.name: p.read_bytes() for p in out.iterdir() if not p.name.startswith("crash-")}
    assert after == before  # whole: no staged file, no lock, nothing replaced
    (log,) = out.glob("crash-*.log")
    assert str(log) in line and "Traceback" in log.read_text()


def test_a_derived_rule_failing_names_the_field_that_was_set(capsys):
    code, stderr = _main(capsys, "validate-sdof", "--set", "load.unbalance_mass=1e300")
    assert code == cli.EXIT_INPUT
    line = _one_line(stderr)
    assert line.startswith("washsim3d: error: load.unbalance_mass = 1e+300 is not allowed")
    assert max(len(word) for word in line.split()) < 40  # no 120-digit number


def test_an_unexpected_error_exits_1_with_one_line_and_a_crash_log(tmp_path, capsys, monkeypatch):
    from washsim3d import sdof

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(sdof, "amplitude", broken)
    monkeypatch.chdir(tmp_path)
    code, stderr = _main(capsys, "sdof", "--params", "thesis_2002")  # the viscous closed form's path
    assert code == cli.EXIT_CRASH
    line = _one_line(stderr)
    (log,) = tmp_path.glob("crash-*.log")
    assert "sdof failed: ZeroDivisionError: a bug" in line and str(log) in line
    assert "Traceback" in log.read_text() and "a bug" in log.read_text()
