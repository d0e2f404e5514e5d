"""Sweeps on a Dask cluster: connecting to its scheduler, and the task that runs one sweep
run on a worker, in a process of its own.

Why a process per run: MuJoCo's control callback is process-global
(:mod:`washsim3d.sim.callback`), so one process can run only one simulation at a time, while a
Dask worker runs as many tasks at once as it has threads (``dask worker`` starts several by
default, ``SLURMCluster`` cores / processes). :func:`run_in_own_process` therefore starts a
fresh Python process for each run and waits for it. Any worker then works: any
``--nthreads``, workers that join the cluster later, even ``LocalCluster(processes=False)``;
nothing is checked at submission because nothing needs to be. ``subprocess`` rather than
``multiprocessing`` / ``ProcessPoolExecutor``: Dask's worker processes are daemonic by
default (``distributed.worker.daemon``) and a daemonic process may not have multiprocessing
children; a plain child process also does not depend on the start method (fork would copy
a threaded worker). The price is a Python start and import per run (about 1 s) against a
run's tens of seconds to minutes.

The child belongs to its worker: it is in a session of its own and ignores SIGINT and
SIGTERM (a Ctrl-C at the worker's terminal, or the end of a Slurm job, reaches every
process; whether the worker goes decides), and it dies with its worker by SIGKILL (Linux:
``PR_SET_PDEATHSIG``; elsewhere a thread that watches its parent). SIGKILL and not a
"mark the run interrupted" signal: the scheduler reruns a lost worker's task on another
worker at once, and an orphan still writing the run directory would race the rerun. What
an orphan leaves is what any killed run leaves (no summary), and the rerun replaces it.

The sweep's output directory must be at the same path on every worker (a shared file
system): runs write their directories there, and the sweep reads them back.
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from washsim3d.errors import InputError

CONNECT_TIMEOUT_S = 5
"""How long to try to reach ``--scheduler`` before giving up (Dask's own default is 30 s)."""

WORKERS_HINT = "dask worker ADDRESS --nthreads 1 --nworkers N"
"""How to start workers, for messages (any --nthreads works; one per process saves memory)."""

_REQUEST, _RESULT = "request.pkl", "result.pkl"


def connect(address: str) -> Any:
    """A ``distributed.Client`` on the scheduler at ``address``.

    Raises :class:`InputError` on ``--scheduler`` (the CLI: one line, exit 2) when the
    ``dask`` extra is missing, the address is malformed, or no scheduler answers within
    :data:`CONNECT_TIMEOUT_S` s.
    """
    try:
        from dask.distributed import Client
    except ImportError:
        raise InputError(
            "--scheduler",
            address,
            "an address usable with the 'dask' extra installed (pip install -e '.[dask]')",
        ) from None
    try:
        return Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except ValueError as err:  # "missing port number", "unknown address scheme"
        raise InputError(
            "--scheduler", address, f"a scheduler address such as tcp://HOST:8786 ({err})"
        ) from None
    except OSError:  # TimeoutError included: nothing answered
        raise InputError(
            "--scheduler",
            address,
            f"the address of a running Dask scheduler (none answered within {CONNECT_TIMEOUT_S} s; "
            f"start one with 'dask scheduler' and workers with '{WORKERS_HINT}')",
        ) from None


def run_in_own_process(
    run: Callable[[str, dict[str, Any], str], dict[str, Any]],
    finished: Callable[[Path], dict[str, Any] | None],
    base_path: str,
    changes: dict[str, Any],
    out: str,
) -> dict[str, Any]:
    """The Dask task: ``run(base_path, changes, out)`` (the sweep's
    :func:`~washsim3d.studies.sweep._run_one`) in a fresh Python process; its result. Both
    functions travel by reference (pickle), so this module imports no study of its own.

    Safe to run again (Dask reruns a task whose worker died, or whose result was lost with
    it): a run directory for which ``finished(out)`` gives a summary holds that task's
    earlier attempt, and its summary is returned without running again. An exception
    of the run is raised here, with the child's traceback as a note.
    """
    summary = finished(Path(out))
    if summary is not None:
        return summary
    with tempfile.TemporaryDirectory(prefix="washsim3d-run-") as tmp:
        work = Path(tmp)
        (work / _REQUEST).write_bytes(pickle.dumps((run, base_path, changes, out, os.getpid())))
        proc = subprocess.Popen(
            [sys.executable, "-m", "washsim3d.studies.cluster", str(work)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # a terminal's Ctrl-C is the worker's to handle
        )
        output, _ = proc.communicate()
        result = work / _RESULT
        if not result.exists():
            tail = output.decode(errors="replace").strip().splitlines()[-5:]
            raise RuntimeError(
                f"the process running {out} exited with code {proc.returncode} and no result"
                + (": " + " | ".join(tail) if tail else "")
            )
        kind, value, trace = pickle.loads(result.read_bytes())
    if kind == "error":
        value.add_note(f"in the run's own process ({sys.executable} -m washsim3d.studies.cluster):\n{trace}")
        raise value
    return value


def _die_with_parent(parent: int) -> None:
    """SIGKILL this process when ``parent`` (the worker) dies: prctl on Linux, else a watchdog."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        linked = libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux
        linked = False
    if os.getppid() != parent:  # it died before prctl
        os._exit(1)
    if not linked:

        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(1.0)
            os._exit(1)

        threading.Thread(target=watch, name="washsim3d-watch-parent", daemon=True).start()


def _child(work: Path) -> int:
    """The run's own process: read the request, run, write (kind, value, traceback) atomically."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    run, base_path, changes, out, parent = pickle.loads((work / _REQUEST).read_bytes())
    _die_with_parent(parent)
    try:
        reply: tuple[str, Any, str] = ("ok", run(base_path, changes, out), "")
    except Exception as err:  # carried to the worker and raised there
        reply = ("error", err, traceback.format_exc())
    try:
        data = pickle.dumps(reply)
        pickle.loads(data)  # an exception whose class cannot be rebuilt (custom __init__) ...
    except Exception:
        error = reply[1]  # ... travels as a RuntimeError with its type and message
        data = pickle.dumps(("error", RuntimeError(f"{type(error).__name__}: {error}"), reply[2]))
    tmp = work / f".{_RESULT}.tmp"
    tmp.write_bytes(data)
    os.replace(tmp, work / _RESULT)
    return 0


if __name__ == "__main__":
    sys.exit(_child(Path(sys.argv[1])))
