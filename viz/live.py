"""A run's Rerun recording streamed while the run goes (``washsim3d run --view``).

The same rows as the finished recording (:func:`viz.recording.write_recording`), logged by
the same functions, part by part: :meth:`LiveRecording.start` logs the axes, the geometry
and the styles once; the simulation calls the recording (its ``observer``) at each health
check with the samples so far, and the new samples' 3D scene and plots go out with
``send_columns`` on the ``sim_time`` timeline (on the whole run's decimation grid, so the
rows are those of the finished file); :meth:`LiveRecording.finish` adds what exists only
after the run (the last sample, the per-window force ratio, strikes, events). A run
without a live recording calls none of this.

Sinks: a spawned viewer (:meth:`LiveRecording.spawn`) or a file (:meth:`LiveRecording.to_file`,
for tests and headless checks).
"""

from __future__ import annotations

import shutil
import sys
import time as wallclock
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from washsim3d.errors import InputError
from washsim3d.machine.params import MachineParams
from washsim3d.trajectory import Trajectory
from washsim3d.viz import blueprint as bp
from washsim3d.viz.recording import (
    FORCE_SCALE_M_PER_N,
    check_force_scale,
    decimation_indices,
    log_after_run,
    log_samples,
    log_static,
    sanitize_application_id,
)

MIN_INTERVAL_S = 0.25
"""Wall-clock seconds between two sends at least (a viewer redraws a few times a second;
the observer is called every 0.1 s of simulated time, several times a wall second)."""
MAX_SHARE = 0.1
"""The most of the run's wall time the sends may take: after a send that took c seconds,
the next waits at least c (1 - MAX_SHARE) / MAX_SHARE (each send costs its new samples
only, so this binds only on a slow sink)."""


FLUSH_TIMEOUT_S = 10.0
"""Seconds ``close`` waits for the sink to take what is logged (a viewer closed by the user
must not hold the command)."""


def viewer_executable() -> str:
    """The Rerun viewer: ``rerun`` on the PATH, else beside this Python (a venv not on the
    PATH); none is an InputError on ``--view``."""
    found = shutil.which("rerun")
    beside = Path(sys.executable).with_name("rerun")
    if found is None and beside.exists():
        found = str(beside)
    if found is None:
        raise InputError("--view", True, "the Rerun viewer installed ('rerun' on the PATH or beside python)")
    return found


class LiveRecording:
    """A recording fed while the run goes: ``start(model)`` (opens the sink, logs the static
    part), then called with a function giving the samples so far (the :meth:`Simulation.run`
    observer), then ``finish(trajectory)``; ``close()`` flushes and disconnects (also after a run that
    stopped early, or never started).

    ``connect(rec)`` opens the sink of the new RecordingStream (:meth:`spawn`,
    :meth:`to_file`): only at ``start``, so a run refused before it spawns no viewer.
    ``params``: the run's machine (each foot's mu, the strikes' layout); the rates and the
    force scale are those of :func:`viz.recording.write_recording`. ``min_interval_s``: wall
    seconds between sends at least, and sends take at most MAX_SHARE of the wall time
    (0: every call sends).
    """

    def __init__(
        self,
        application_id: str,
        params: MachineParams,
        *,
        connect: Callable[[rr.RecordingStream], None],
        max_rate_hz: float = 30.0,
        scalar_rate_hz: float = 100.0,
        force_scale_m_per_n: float = FORCE_SCALE_M_PER_N,
        min_interval_s: float = MIN_INTERVAL_S,
    ) -> None:
        if not isinstance(params, MachineParams):
            raise InputError("params", params, "the run's MachineParams")
        check_force_scale(force_scale_m_per_n)
        decimation_indices(np.zeros(0), max_rate_hz)  # the rates checked before the run
        decimation_indices(np.zeros(0), scalar_rate_hz)
        if not min_interval_s >= 0:
            raise InputError("min_interval_s", min_interval_s, "a wall-clock interval >= 0 s")
        self.application_id = sanitize_application_id(application_id)
        self.params, self.connect = params, connect
        self.rates = {"max_rate_hz": max_rate_hz, "scalar_rate_hz": scalar_rate_hz}
        self.force_scale = force_scale_m_per_n
        self.min_interval_s = min_interval_s
        self.rec: rr.RecordingStream | None = None
        self.model: mujoco.MjModel | None = None
        self.sent = 0
        """Samples before this index are sent (those on the decimation grid)."""
        self.sends = 0
        self.sent_times: list[float] = []
        """sim_time [s] of the last sample of each send (increasing while the run goes)."""
        self.send_s = 0.0
        """Wall seconds spent sending (finish included)."""
        self.observe_s = 0.0
        """Wall seconds of the observer's sends while the run went, the samples' flush included."""
        self._slip: np.ndarray | None = None
        self._next = 0.0

    @classmethod
    def spawn(cls, application_id: str, params: MachineParams, **options: Any) -> LiveRecording:
        """Stream to a Rerun viewer spawned at ``start`` (with the default blueprint); the
        viewer (:func:`viewer_executable`) is looked for now, before the run."""
        executable = viewer_executable()

        def connect(rec: rr.RecordingStream) -> None:
            rr.sinks.spawn(
                executable_path=executable, default_blueprint=bp.make_blueprint(params), recording=rec
            )

        return cls(application_id, params, connect=connect, **options)

    @classmethod
    def to_file(cls, path: Path, application_id: str, params: MachineParams, **options: Any) -> LiveRecording:
        """Stream to an .rrd file at ``path`` (a viewer-less sink: tests, headless checks)."""

        def connect(rec: rr.RecordingStream) -> None:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            rec.save(path, default_blueprint=bp.make_blueprint(params))

        return cls(application_id, params, connect=connect, **options)

    def start(self, model: mujoco.MjModel) -> None:
        """Open the sink and log what does not change in time (before the run)."""
        self.rec = rr.RecordingStream(self.application_id)
        self.connect(self.rec)
        self.model = model
        log_static(self.rec, model)

    def __call__(self, samples: Callable[[], Trajectory]) -> None:
        """The observer of :meth:`Simulation.run`: ``samples()`` is the run so far. Sends its
        new samples but the last (it may be the run's last sample, which the finished
        recording keeps off the grid too), at most every ``min_interval_s`` wall seconds."""
        now = wallclock.perf_counter()
        if now < self._next or self.model is None:
            return
        trajectory = samples()
        n = len(trajectory["time"]) - 1  # the last sample waits for the next send or finish
        if n - self.sent < 1 or n < 3:  # 3: the grid's stride is known
            return
        head = Trajectory(signals={k: v[:n] for k, v in trajectory.signals.items()})
        self._send(head, final=False)
        self.sent = n
        if self.min_interval_s > 0:
            self._next = now + max(self.min_interval_s, (wallclock.perf_counter() - now) / MAX_SHARE)
        self.observe_s += wallclock.perf_counter() - now

    def finish(self, trajectory: Trajectory) -> None:
        """The rest of the finished run (its last sample included) and what is known only after it."""
        if self.model is None:
            raise InputError("LiveRecording", "finish", "start(model) before the run")
        self._send(trajectory, final=True)
        self.sent = len(trajectory["time"])
        started = wallclock.perf_counter()
        log_after_run(
            self.rec,
            trajectory,
            self.params,
            scalar_rate_hz=self.rates["scalar_rate_hz"],
            force_scale=self.force_scale,
        )
        self.send_s += wallclock.perf_counter() - started

    def close(self) -> None:
        """Flush what is logged and disconnect (the viewer keeps what it has). A sink that
        does not take it all in FLUSH_TIMEOUT_S (a viewer the user closed) is a warning, not
        an error: the run and its files are complete without it."""
        if self.rec is None:
            return
        try:
            self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except RuntimeError as err:  # rerun: "Flush timed out - not all log messages were sent"
            warnings.warn(f"the live viewer did not take all of the recording ({err})", stacklevel=2)
        self.rec.disconnect()
        self.rec = None

    def _send(self, trajectory: Trajectory, *, final: bool) -> None:
        started = wallclock.perf_counter()
        self._slip = log_samples(
            self.rec,
            self.model,
            trajectory,
            self.params,
            start=self.sent,
            final=final,
            slip=self._slip,
            force_scale=self.force_scale,
            **self.rates,
        )
        self.sends += 1
        self.sent_times.append(float(trajectory["time"][-1]))
        self.send_s += wallclock.perf_counter() - started
