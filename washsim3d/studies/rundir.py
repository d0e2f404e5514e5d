"""Run directories: one owner at a time, and a new run replacing an old one atomically.

Files, by the ``status`` of ``summary.json`` (written by :mod:`washsim3d.studies.experiment`):
``"ok"`` (``scenario.toml``, ``summary.json``, and with the outputs asked for
``trajectory.npz``, ``baseline_trajectory.npz``, ``recording.rrd``), ``"diverged"``
(scenario and summary only), ``"interrupted"`` (scenario, summary and the
``partial_*.npz`` recorded); no ``summary.json``: nothing finished.

Ownership: :class:`DirLock` holds ``<dir>/.lock`` (``fcntl.flock``, with the holder's pid
and host in it) from before the first write to after the last rename; a second process
gets :class:`DirectoryLocked` at once. The kernel releases a dead holder's lock, so a stale
lock file is simply taken over; leftovers of a killed process (``.*.staged.*``) are
(and ``.*.tmp*``) removed once the lock is held.

Replacing a run: the new files and summary are written under per-process temporary names
(``.<name>.<pid>.staged<suffix>``) beside the old ones (:func:`stage`); then, with SIGINT
and SIGTERM held, the old summary is removed first, the new files renamed in, the new
summary last (:func:`swap`). A kill at any moment, SIGKILL included, leaves the old run
whole, the new one whole, or no summary (unfinished), never a summary beside another run's
files.
"""

from __future__ import annotations

import errno
import fcntl
import json
import math
import os
import socket
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from washsim3d.errors import InputError
from washsim3d.studies.interrupts import held_signals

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

LOCK = ".lock"
STAGED = ".*.staged*"
"""Temporary names of :func:`stage` (any process's)."""
ATOMIC = ".*.tmp*"
"""Temporary names of :func:`washsim3d.files.atomic_write` (results.csv of a sweep)."""

Writer = Callable[[Path], None]

_NOT_CREATABLE = (errno.ENOENT, errno.ENOTDIR, errno.EROFS, errno.EEXIST, errno.ENAMETOOLONG, errno.EINVAL)
"""Errors of ``mkdir`` that are the path's fault, not the system's (e.g. a path under /proc)."""


class DirectoryLocked(InputError):
    """Another process holds the directory's lock (exit 2: not this run's to write)."""

    def __init__(self, field: str, directory: Path, holder: str) -> None:
        super().__init__(field, str(directory), "a directory no other washsim3d process is writing")
        self.directory = directory
        self.holder = holder
        self.args = (
            f"{directory} is locked by another washsim3d process ({holder}; lock file "
            f"{directory / LOCK}): wait for it to finish or stop it",
        )


def check_directory(path: Path, *, field: str = "--out") -> None:
    """``path`` must be a directory or not exist yet (then its nearest existing parent must be one)."""
    if path.exists() and not path.is_dir():
        raise InputError(field, str(path), "a directory (this path is a file)")
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(field, str(path), f"a directory ({parent} is a file)")
            break


class DirLock:
    """``<directory>/.lock`` held with ``flock`` (created with the directory if need be).

    Exclusive and non-blocking: :class:`DirectoryLocked` names the holder when another
    process has it. The lock file is removed on release (while still locked, and a taker
    checks that the file it locked is still the one at the path, so removal is safe).
    """

    def __init__(self, directory: Path, *, field: str = "--out") -> None:
        self.directory = directory
        self.field = field
        self.path = directory / LOCK
        self.fd: int | None = None

    def __enter__(self) -> DirLock:
        check_directory(self.directory, field=self.field)
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            while self.fd is None:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    holder = _holder(fd)
                    os.close(fd)
                    raise DirectoryLocked(self.field, self.directory, holder) from None
                if _same_file(fd, self.path):
                    self.fd = fd
                else:  # released and removed by its holder meanwhile: lock the new one
                    os.close(fd)
            os.ftruncate(self.fd, 0)
            os.write(self.fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        except PermissionError as err:
            self._release()
            raise InputError(
                self.field, str(self.directory), f"a directory this user can write ({err.strerror})"
            ) from None
        except OSError as err:
            self._release()
            if is_disk_full(err) or err.errno not in _NOT_CREATABLE:
                raise
            raise InputError(
                self.field, str(self.directory), f"a directory that can be created ({err.strerror})"
            ) from None
        except BaseException:
            self._release()
            raise
        for pattern in (STAGED, ATOMIC):  # of an earlier process, killed while writing
            for left in self.directory.glob(pattern):
                os.unlink(left)
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, tb: TracebackType | None
    ) -> None:
        self._release()

    def _release(self) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)  # os, not Path: the commit tests count Path.unlink calls
        except FileNotFoundError:
            pass
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)
        self.fd = None


def _same_file(fd: int, path: Path) -> bool:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    mine = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino)


def _holder(fd: int) -> str:
    """What the holder wrote into the lock file ("pid N on HOST"), waiting briefly for it
    (the holder writes just after taking the lock)."""
    for _ in range(20):
        text = os.pread(fd, 200, 0).decode(errors="replace").strip()
        if text:
            return text
        time.sleep(0.025)
    return "pid unknown"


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
    check_directory(out)
    status = run_status(out)
    if status == "ok" and not force:
        raise InputError(
            "--out",
            str(out),
            "a new run directory (this one holds a finished run; pass --force to overwrite)",
        )
    return status


def stage(out: Path, files: dict[str, Writer], summary: dict[str, Any]) -> dict[str, Path]:
    """Write ``files`` and the summary under temporary names in ``out`` (the old run untouched);
    on any failure (a full disk included) the temporary files are removed. SIGINT and SIGTERM
    wait while a trajectory (.npz) is written, and interrupt after it."""
    staged: dict[str, Path] = {}
    text = json.dumps(summary, indent=2)
    try:
        for name, write in {**files, SUMMARY: lambda tmp: tmp.write_text(text)}.items():
            tmp = out / f".{name}.{os.getpid()}.staged{Path(name).suffix}"
            staged[name] = tmp
            if tmp.suffix == ".npz":
                # numpy's savez stopped inside its zip file raises its own error over the
                # KeyboardInterrupt and leaves the file open (printed again when collected); a
                # signal waits for the file instead: 0.94 s for the default 170 s program's
                with held_signals():
                    write(tmp)
            else:
                write(tmp)
    except BaseException:
        for tmp in staged.values():
            tmp.unlink(missing_ok=True)
        raise
    return staged


def swap(out: Path, staged: dict[str, Path]) -> None:
    """Replace the run in ``out`` by the staged one: the old summary goes first, the new one
    comes last, with SIGINT and SIGTERM held (delivered after)."""
    with held_signals():
        (out / SUMMARY).unlink(missing_ok=True)
        for name in RUN_FILES:
            if name not in staged:
                (out / name).unlink(missing_ok=True)
        for name, tmp in staged.items():
            if name != SUMMARY:
                os.replace(tmp, out / name)
        os.replace(staged[SUMMARY], out / SUMMARY)


def commit(out: Path, files: dict[str, Writer], summary: dict[str, Any]) -> None:
    swap(out, stage(out, files, summary))


def finite(value: Any) -> Any:
    """JSON has no NaN: non-finite floats become None (arrays become lists)."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def is_disk_full(err: BaseException) -> bool:
    """A full disk or quota: the system's fault, not the input's (a crash, exit 1)."""
    return isinstance(err, OSError) and err.errno in (errno.ENOSPC, errno.EDQUOT)
