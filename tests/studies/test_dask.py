"""The distributed sweep engine (washsim3d.studies.cluster, sweep._execute_dask) on real Dask clusters.

Every cluster here is on 127.0.0.1: a LocalCluster of worker processes, and a scheduler and
workers started as separate processes (``python -m dask scheduler`` / ``dask worker``), as a
user would. Each test's table must equal the local sweep's, byte for byte; a worker killed
mid-sweep, a worker with several threads and an unreachable scheduler are covered.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import psutil
import pytest
import tomli_w

from washsim3d.studies.sweep import run_sweep

# Runs of 6 s of simulated time (about 2 s each): long enough to kill a worker in one.
TINY = {
    "name": "tiny_walk",
    "load": {"unbalance_kg": 3.5},
    "floor": {"mu": 0.3},
    "program": {
        "segment": [
            {"kind": "ramp", "to_rpm": 100.0, "duration_s": 2.0},
            {"kind": "ramp", "to_rpm": 600.0, "duration_s": 2.5},
            {"kind": "hold", "speed_rpm": 600.0, "duration_s": 1.5},
        ]
    },
    "outputs": {"recording": False},
}

MINI_SWEEP = """
name = "mini"
scenario = "tiny.toml"
[grid]
"load.unbalance_kg" = [0.0, 3.5]
"program.spin_rpm" = [400.0, 600.0]
[set]
"run.baseline" = false
"outputs.trajectory" = false
"""

BOUND_S = 240  # the most any one sweep or wait here may take (2 shared cores)


@pytest.fixture(scope="module")
def mini_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from washsim3d.inputs.scenario import scenario_from_dict

    root = tmp_path_factory.mktemp("dask_sweep")
    scenario_from_dict(dict(TINY), where="check", base_dir=None)
    (root / "tiny.toml").write_text(tomli_w.dumps(TINY))
    path = root / "mini_sweep.toml"
    path.write_text(MINI_SWEEP)
    return path


@pytest.fixture(scope="module")
def local_table(mini_sweep: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    """results.csv of the same sweep in local processes: what every cluster must reproduce."""
    results = run_sweep(mini_sweep, tmp_path_factory.mktemp("local") / "sweep", workers=2)
    rows = list(csv.DictReader(results.open()))
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    return results.read_text()


def _sweep_cli(mini_sweep: Path, out: Path, scheduler: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "washsim3d",
        "sweep",
        str(mini_sweep),
        "--out",
        str(out),
        "--scheduler",
        scheduler,
    ]


def _closed_port() -> int:
    with socket.socket() as sock:  # bound, never listening, then closed: nothing answers there
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # the process and its children (a nanny's worker)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


@contextmanager
def cli_cluster(tmp_path: Path, nthreads: list[int]) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A scheduler and one ``dask worker`` (with its nanny) per entry of ``nthreads``, each a
    process group of its own on 127.0.0.1; the scheduler's address and the worker processes.
    Every process is killed on the way out."""
    from dask.distributed import Client

    dask = [sys.executable, "-m", "dask"]
    info = tmp_path / "scheduler.json"
    log = (tmp_path / "cluster.log").open("wb")
    procs: list[subprocess.Popen] = []
    workers: list[subprocess.Popen] = []

    def start(args: list[str]) -> subprocess.Popen:
        proc = subprocess.Popen(args, stdout=log, stderr=log, start_new_session=True, cwd=tmp_path)
        procs.append(proc)
        return proc

    try:
        start([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"]
              + ["--scheduler-file", str(info)])  # fmt: skip
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "cluster.log").read_text()
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        for n in nthreads:
            workers.append(
                start(
                    [*dask, "worker", address, "--nthreads", str(n), "--host", "127.0.0.1", "--no-dashboard"]
                    + ["--local-directory", str(tmp_path / "dask-worker-space")]
                )  # fmt: skip
            )
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(len(nthreads), timeout=120)
        yield address, workers
    finally:
        for proc in reversed(procs):
            _kill_group(proc)
        log.close()


def _run_children(worker: subprocess.Popen) -> list[psutil.Process]:
    """The runs' own processes (washsim3d.studies.cluster) under a ``dask worker`` process."""
    try:
        tree = psutil.Process(worker.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    found = []
    for proc in tree:
        try:
            if "washsim3d.studies.cluster" in proc.cmdline():
                found.append(proc)
        except psutil.Error:  # gone meanwhile
            pass
    return found


# slow (14 s): test_sweep_cli_on_a_scheduler_and_two_worker_processes runs Dask in the default suite
@pytest.mark.slow
def test_dask_scheduler_gives_the_same_table(mini_sweep, local_table, tmp_path):
    # A LocalCluster of worker processes: the same runs, the same numbers as local processes.
    from dask.distributed import LocalCluster

    local = list(csv.DictReader(local_table.splitlines()))
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        results = run_sweep(mini_sweep, tmp_path / "dask", scheduler=cluster.scheduler_address)
    remote = list(csv.DictReader(results.open()))
    assert [r["walk_m"] for r in remote] == [r["walk_m"] for r in local]
    assert results.read_text() == local_table


def test_sweep_cli_on_a_scheduler_and_two_worker_processes(mini_sweep, local_table, tmp_path):
    with cli_cluster(tmp_path, [1, 1]) as (address, _):
        out = tmp_path / "sweep"
        done = subprocess.run(
            _sweep_cli(mini_sweep, out, address), capture_output=True, text=True, timeout=BOUND_S, check=False
        )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert (out / "results.csv").read_text() == local_table


# slow (issue 23 wave: the suite at 14.5 min on 2 cores): run with pytest -m slow
@pytest.mark.slow
def test_a_worker_killed_mid_sweep_is_survived(mini_sweep, local_table, tmp_path):
    # SIGKILL one worker (nanny and worker: a lost node) while it runs a run and after a run
    # has finished: its run is redone on the other worker, nothing finished is redone or
    # lost, the run's own process dies with its worker, and the table is the local one.
    with cli_cluster(tmp_path, [1, 1]) as (address, workers):
        out = tmp_path / "sweep"
        sweep = subprocess.Popen(
            _sweep_cli(mini_sweep, out, address), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        try:
            victim, children, finished = None, [], {}
            deadline = time.monotonic() + BOUND_S
            while victim is None and time.monotonic() < deadline and sweep.poll() is None:
                finished = {
                    p.parent.name: p.stat().st_mtime_ns
                    for p in out.glob("*/summary.json")
                    if json.loads(p.read_text()).get("status") == "ok"
                }
                if finished:
                    for worker in workers:
                        children = _run_children(worker)
                        if children:
                            victim = worker
                            break
                time.sleep(0.05)
            assert victim is not None, "no worker was running a run after the first had finished"
            assert len(finished) < 4
            _kill_group(victim)
            stdout, stderr = sweep.communicate(timeout=BOUND_S)
        finally:
            if sweep.poll() is None:
                sweep.kill()
                sweep.wait(timeout=30)
    assert sweep.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert (out / "results.csv").read_text() == local_table
    for run_id, mtime in finished.items():  # finished before the kill: kept, not redone
        assert (out / run_id / "summary.json").stat().st_mtime_ns == mtime
    for child in children:
        assert not child.is_running() or child.status() == psutil.STATUS_ZOMBIE


# slow (issue 23 wave: the suite at 14.5 min on 2 cores): run with pytest -m slow
@pytest.mark.slow
def test_a_worker_with_two_threads_runs_one_simulation_per_process(mini_sweep, local_table, tmp_path):
    # `dask worker` as usually started: several threads run tasks at once. Each run has a
    # process of its own (MuJoCo's callback is process-global), so the numbers are the same.
    with cli_cluster(tmp_path, [2]) as (address, _):
        results = run_sweep(mini_sweep, tmp_path / "sweep", scheduler=address)
    assert results.read_text() == local_table


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:{closed}", "127.0.0.1", "nosuch://127.0.0.1:1"])
def test_an_unreachable_or_malformed_scheduler_is_one_line_and_exit_2(mini_sweep, tmp_path, address):
    # Bounded loosely (Python's start and imports on busy shared cores take seconds); Dask's
    # default connect timeout alone is 30 s. The connect itself is timed below.
    address = address.format(closed=_closed_port())
    start = time.monotonic()
    done = subprocess.run(
        _sweep_cli(mini_sweep, tmp_path / "sweep", address),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert time.monotonic() - start < 25
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert "--scheduler" in lines[0] and address in lines[0]


def test_connecting_gives_up_after_the_connect_timeout():
    from washsim3d.errors import InputError
    from washsim3d.studies.cluster import CONNECT_TIMEOUT_S, connect

    address = f"tcp://127.0.0.1:{_closed_port()}"
    start = time.monotonic()
    with pytest.raises(InputError) as err:
        connect(address)
    assert time.monotonic() - start < CONNECT_TIMEOUT_S + 5
    assert err.value.field == "--scheduler" and err.value.value == address
    assert "dask scheduler" in err.value.allowed and "--nthreads 1 --nworkers N" in err.value.allowed


def test_a_rerun_task_returns_the_finished_summary_and_errors_come_back(tmp_path):
    # Dask reruns a task whose worker died, perhaps after the run had finished: the summary
    # there is returned, nothing is run again. An error in the run's process is raised in the
    # task, naming what failed, with the child's traceback as a note.
    from washsim3d.studies.cluster import run_in_own_process
    from washsim3d.studies.sweep import _run_one, finished_run

    run = tmp_path / "0000_done"
    run.mkdir()
    summary = {"status": "ok", "walk_m": 0.0123}
    (run / "summary.json").write_text(json.dumps(summary))
    before = (run / "summary.json").stat().st_mtime_ns
    assert run_in_own_process(_run_one, finished_run, str(tmp_path / "missing.toml"), {}, str(run)) == summary
    assert (run / "summary.json").stat().st_mtime_ns == before
    with pytest.raises(RuntimeError, match="InputError: .*missing.toml") as err:
        missing, new = str(tmp_path / "missing.toml"), str(tmp_path / "0001_new")
        run_in_own_process(_run_one, finished_run, missing, {}, new)
    assert any("Traceback" in note for note in err.value.__notes__)
    assert not (tmp_path / "0001_new").exists()
