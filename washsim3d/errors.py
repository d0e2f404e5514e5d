"""The one error type a user sees: it names the field, the value and what is allowed."""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input (parameter, option, scenario key).

    The CLI prints ``str(error)`` as one line and exits with code 2, without a traceback.
    """

    def __init__(self, field: str, value: object, allowed: str, *, where: str = "") -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        self.where = where
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}{field} = {value!r} is not allowed; expected {allowed}")


class SimulationDiverged(RuntimeError):
    """A simulation left the physically meaningful range; carries the time and the cause.

    ``last_good_state``: time, qpos and qvel at the last check that passed (None if unknown).
    """

    def __init__(self, time_s: float, cause: str) -> None:
        self.time_s = time_s
        self.cause = cause
        self.last_good_state: dict | None = None
        super().__init__(f"simulation diverged at t = {time_s:.4f} s: {cause}")


class SimulationInterrupted(RuntimeError):
    """Ctrl-C (SIGINT) or SIGTERM stopped a run: the time reached and what was recorded."""

    def __init__(self, time_s: float, partial: object) -> None:
        self.time_s = time_s
        self.partial = partial  # the Trajectory up to time_s
        super().__init__(f"interrupted at t = {time_s:.4f} s")


class SimulationBusy(RuntimeError):
    """A second simulation in a process that already runs one.

    MuJoCo's control callback is process-global, so one process runs one simulation at a
    time: sweeps use one process per run, and a Dask worker must run one thread.
    """
