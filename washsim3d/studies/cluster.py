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

import logging
import os
import pickle
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from washsim3d.errors import InputError

CONNECT_TIMEOUT_S = 5
"""How long to try to reach ``--scheduler`` before giving up (Dask's own default is 30 s)."""

WORKERS_HINT = "dask worker ADDRESS --nthreads 1 --nworkers N"
"""How to start workers, for messages (any --nthreads works; one per process saves memory)."""

_REQUEST, _RESULT = "request.pkl", "result.pkl"


HANDSHAKE_MARGIN_S = 2
"""s beyond CONNECT_TIMEOUT_S for Dask's handshake: Dask's own timeout does not bound it, so
a TCP service that is not Dask (an HTTP server, the dashboard's port) held the client forever."""


def connect(address: str) -> Any:
    """A ``distributed.Client`` on the scheduler at ``address``.

    Raises :class:`InputError` on ``--scheduler`` (the CLI: one line, exit 2) when the
    ``dask`` extra is missing, the address is malformed, no scheduler answers within
    :data:`CONNECT_TIMEOUT_S` s, or what answers is not a Dask scheduler (no handshake within
    :data:`HANDSHAKE_MARGIN_S` s more, or a reply Dask cannot read: an SSH banner). The
    attempt runs in a thread while this one waits, so Ctrl-C and SIGTERM stop it at any
    moment (a KeyboardInterrupt here; the thread is a daemon and is dropped).
    """
    try:
        from dask.distributed import Client
    except ImportError:
        raise InputError(
            "--scheduler",
            address,
            "an address usable with the 'dask' extra installed (pip install -e '.[dask]')",
        ) from None
    outcome: dict[str, Any] = {}
    abandoned = threading.Event()

    def attempt() -> None:
        try:
            client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except BaseException as err:  # its kind and text carried to the waiting thread, not the
            # exception: its traceback holds the half-made Client, whose __del__ at exit would
            # wait 10 s for a loop that is gone and print a traceback
            kind = (
                "address" if isinstance(err, ValueError) and not isinstance(err, UnicodeError)
                else "unreachable" if isinstance(err, OSError)
                else "stopped" if isinstance(err, (KeyboardInterrupt, SystemExit))
                else "not dask"
            )  # fmt: skip
            outcome["error"] = (kind, type(err).__name__, " ".join(str(err).split()))
            return
        if abandoned.is_set():  # connected after all, too late: nobody will use it
            client.close()
        else:
            outcome["client"] = client

    thread = threading.Thread(target=attempt, name="washsim3d-dask-connect", daemon=True)
    thread.start()
    try:
        thread.join(CONNECT_TIMEOUT_S + HANDSHAKE_MARGIN_S)  # a signal interrupts the wait
    finally:
        if thread.is_alive():
            abandoned.set()
    if "client" in outcome:
        return outcome["client"]
    error = outcome.get("error")
    not_dask = (
        "a Dask scheduler's address (the service there is not one: {}; a scheduler listens on "
        "tcp://HOST:8786 by default, its dashboard on 8787)"
    )
    if error is None:  # still waiting: it accepted the connection but never spoke Dask
        raise InputError(
            "--scheduler",
            address,
            not_dask.format(f"no Dask handshake within {CONNECT_TIMEOUT_S + HANDSHAKE_MARGIN_S} s"),
        )
    kind, name, text = error
    if kind == "address":  # "missing port number", "unknown address scheme"
        raise InputError("--scheduler", address, f"a scheduler address such as tcp://HOST:8786 ({text})")
    if kind == "unreachable":  # TimeoutError included: nothing answered
        raise InputError(
            "--scheduler",
            address,
            f"the address of a running Dask scheduler (none answered within {CONNECT_TIMEOUT_S} s; "
            f"start one with 'dask scheduler' and workers with '{WORKERS_HINT}')",
        )
    if kind == "stopped":
        raise KeyboardInterrupt
    # MemoryError ("Unable to allocate 2.82 EiB": a banner read as a frame length), a decode error...
    raise InputError("--scheduler", address, not_dask.format(f"its reply is not Dask's, {name}"))


NO_WORKER_NOTE_S = 10.0
"""s without a connected worker after which a sweep on a cluster says so (once)."""


class Watch:
    """The client's scheduler while a sweep waits on it: ``alive()`` false once the connection
    is lost (the client gives up reconnecting, or a future was cancelled with it), and a note
    on stderr once no worker has been connected for :data:`NO_WORKER_NOTE_S` s."""

    def __init__(self, client: Any, address: str, *, note_after_s: float | None = None) -> None:
        self.client, self.address = client, address
        self.note_after_s = NO_WORKER_NOTE_S if note_after_s is None else note_after_s
        self.since = time.monotonic()
        self.checked = self.since
        self.noted = False
        self.gone = False

    def alive(self) -> bool:
        if self.gone:
            return False
        status = getattr(self.client, "status", "running")
        if status in ("closed", "closing", "failed"):
            self.gone = True
            return False
        now = time.monotonic()
        if not self.noted and now - self.checked >= 1.0:
            self.checked = now
            try:
                workers = len(self.client.scheduler_info().get("workers", {}))
            except Exception:  # reconnecting: asked again next time
                workers = 1
            if workers:
                self.since = now
            elif now - self.since >= self.note_after_s:
                self.noted = True
                print(
                    f"washsim3d: note: no Dask worker is connected to {self.address} (for "
                    f"{now - self.since:.0f} s); the runs wait for one: {WORKERS_HINT}",
                    file=sys.stderr,
                    flush=True,
                )
        return True

    def lost_line(self) -> str:
        return f"the Dask scheduler at {self.address} was lost (connection closed)"


def lost(error: BaseException) -> bool:
    """A future's error that says its scheduler went away (not the run's own error)."""
    text = f"{type(error).__name__} {error}"
    return "connection-lost" in text or "CancelledError" in text or "CommClosedError" in text


@contextmanager
def quiet_distributed() -> Iterator[None]:
    """distributed's loggers below CRITICAL while a sweep uses the cluster: a lost scheduler is
    the sweep's one line, not 35 lines of reconnection tracebacks."""
    loggers = [logging.getLogger(name) for name in ("distributed", "distributed.client", "tornado")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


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
    remove_stale_temporaries()
    summary = finished(Path(out))
    if summary is not None:
        return summary
    with tempfile.TemporaryDirectory(prefix=f"{TEMP_PREFIX}{os.getpid()}-") as tmp:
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


TEMP_PREFIX = "washsim3d-run-"
"""A task's temporary directory: ``washsim3d-run-<worker pid>-<random>``."""


def remove_stale_temporaries() -> None:
    """Remove this user's task directories whose worker process is gone (a task killed with
    its worker cannot remove its own); any other is left alone."""
    import re
    import shutil

    root = Path(tempfile.gettempdir())
    try:
        entries = list(root.glob(f"{TEMP_PREFIX}*"))
    except OSError:
        return
    for path in entries:
        found = re.fullmatch(rf"{re.escape(TEMP_PREFIX)}(\d+)-.+", path.name)
        if found is None or int(found[1]) == os.getpid():
            continue
        try:
            if path.lstat().st_uid != os.getuid() or not path.is_dir():
                continue
            os.kill(int(found[1]), 0)
        except ProcessLookupError:  # its worker is gone
            shutil.rmtree(path, ignore_errors=True)
        except (OSError, OverflowError):  # another user's process, or not ours to judge
            continue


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
