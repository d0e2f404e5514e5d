"""Ctrl-C and SIGTERM, in one place: the CLI, a run, the sweep's process and its workers.

A signal becomes a KeyboardInterrupt in the main thread, and :data:`interrupt` remembers
it (``pending``) so that a run raises it again at its next progress report should a C
callback swallow it (numba reports an exception raised in its ctypes callbacks and goes
on). :func:`installed` puts the handler and the ``sys.unraisablehook`` filter in place for
one CLI command; :func:`held_signals` defers both signals over a few renames;
:func:`worker_init` and :class:`Stop` are the sweep's worker and parent sides.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupt:
    """The pending flag and the handler of a run (``interrupt``): a KeyboardInterrupt now,
    as Python's own SIGINT handler, and again at :meth:`check`. :func:`run_scenario`
    clears it when it handles the interruption."""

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


interrupt = Interrupt()


def _on_signal(signum: int, frame: Any) -> None:
    """The CLI's SIGINT and SIGTERM handler. A second signal while the first one's is still
    pending (swallowed by a C callback, not yet raised again) ends the process as the
    default would."""
    if interrupt.pending:
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
    interrupt(signum, frame)


@contextmanager
def installed() -> Iterator[None]:
    """For one CLI command: a fresh :data:`interrupt`, its handler for SIGINT and SIGTERM
    (where Python's own or the default is in place) and the quiet ``sys.unraisablehook``;
    everything put back on exit."""
    interrupt.clear()  # main() called again in one process: a fresh start
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in SIGNALS:
            if signal.getsignal(sig) in (signal.default_int_handler, signal.SIG_DFL):
                previous[sig] = signal.signal(sig, _on_signal)
    hook = sys.unraisablehook
    sys.unraisablehook = interrupt.quiet(hook)
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextmanager
def held_signals() -> Iterator[None]:
    """SIGINT and SIGTERM recorded instead of handled, then delivered on exit (main thread
    only: Python runs signal handlers there, so another thread is never interrupted)."""
    caught: list[int] = []
    previous: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        handlers = {s: signal.getsignal(s) for s in SIGNALS}
        if all(h is not None for h in handlers.values()):  # None: set outside Python, kept
            for s in SIGNALS:
                previous[s] = signal.signal(s, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(caught):
            signal.raise_signal(s)


# --- sweeps: the worker processes and the sweep's own process ---------------------------------


class Worker:
    """A sweep worker process's state: running a run (``busy``), told to stop (SIGTERM or
    SIGINT: ``stopping``), its parent's pid (``parent``, set where the kernel will signal
    the parent's death)."""

    def __init__(self) -> None:
        self.busy = False
        self.stopping = False
        self.parent: int | None = None

    def orphaned(self) -> bool:
        """Its sweep process died (SIGKILL): it would wait for work forever."""
        return self.parent is not None and os.getppid() != self.parent

    @contextmanager
    def running(self) -> Iterator[None]:
        """One run; a worker told to stop whose parent is gone exits after it (the run is
        marked; there is nobody to tell)."""
        self.busy = True
        try:
            yield
        finally:
            self.busy = False
            if self.stopping and self.orphaned():
                os._exit(1)

    def on_signal(self, signum: int, frame: Any) -> None:
        first = not self.stopping
        self.stopping = True
        if self.busy:
            if first:  # a second signal (the parent's, after Ctrl-C) is ignored
                interrupt(signum, frame)
        elif self.orphaned():  # idle, waiting for work that will never come
            os._exit(1)


worker = Worker()
"""This process's worker state (meaningful only in a sweep's worker process)."""

PR_SET_PDEATHSIG = 1


def worker_init() -> None:
    """Worker processes: SIGTERM and SIGINT interrupt the run in progress (which marks itself
    interrupted), once; and on Linux the worker gets SIGTERM when the sweep's process dies,
    even by SIGKILL, so that it marks its run and exits rather than running on beside a
    resumed sweep, or waiting forever for work."""
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, worker.on_signal)
    sys.unraisablehook = interrupt.quiet(sys.unraisablehook)
    parent = os.getppid()
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
            return
    except (OSError, AttributeError):  # not Linux
        return
    worker.parent = parent
    if os.getppid() != parent:  # it died before prctl
        os.kill(os.getpid(), signal.SIGTERM)


class Stop:
    """SIGINT and SIGTERM in the sweep's process set ``requested`` (runs are no longer
    started); while ``in_run`` (a run executing in this process) or ``waiting`` (a blocking
    Dask wait) the first one also raises KeyboardInterrupt there."""

    def __init__(self) -> None:
        self.requested = False
        self.in_run = False
        self.waiting = False
        self.cause = ""  # why, if not a signal

    def __call__(self, signum: int, frame: Any) -> None:
        self.requested = True
        if self.in_run:
            self.in_run = False
            interrupt(signum, frame)
        if self.waiting:
            self.waiting = False
            raise KeyboardInterrupt

    @contextmanager
    def installed(self) -> Iterator[None]:
        previous = {}
        if threading.current_thread() is threading.main_thread():  # else no signal reaches us
            if all(signal.getsignal(s) is not None for s in SIGNALS):
                previous = {s: signal.signal(s, self) for s in SIGNALS}
        try:
            yield
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
