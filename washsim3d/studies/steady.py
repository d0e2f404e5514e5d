"""The drum held at a constant speed until steady state (``washsim3d spin``, the SDOF validation).

The drum's speed servo holds omega; after ``settle_s`` the tub displacement, its rotation
and the cabinet's motion on the floor are recorded, and the steady amplitudes are the
omega-harmonic of each signal over a whole number of revolutions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from washsim3d.analysis import signals
from washsim3d.errors import InputError
from washsim3d.machine.drive import MAX_SPEED_RPM
from washsim3d.machine.model import FULL, Constraints
from washsim3d.machine.params import MachineParams
from washsim3d.sdof import harmonic_amplitude
from washsim3d.sim.simulation import Simulation
from washsim3d.units import RPM

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class SteadyState:
    """Steady response at one drum speed.

    ``tub_amplitude`` (m) and ``tub_rotation_amplitude`` (rad) are per axis (x, y, z) of
    the cabinet frame. The cabinet's motion on the floor is split at ``settle_s``: the drum
    starts at full speed from rest, and that kick slides the cabinet (tens of mm in the first
    50 ms on the soft-contact machines), which says nothing of how the machine walks once it
    spins steadily. ``time`` (s), ``tub_displacement`` (n, 3) m, ``cabinet_position`` (n, 3) m
    and ``cabinet_yaw`` (n,) rad are the recorded series (one sample per step).
    """

    speed_rpm: float
    tub_amplitude: np.ndarray
    tub_rotation_amplitude: np.ndarray
    time: np.ndarray
    tub_displacement: np.ndarray
    cabinet_position: np.ndarray
    cabinet_yaw: np.ndarray
    settle_s: float = 0.0

    @property
    def _settled(self) -> int:
        """The index of the first sample at or after ``settle_s``."""
        return int(np.searchsorted(self.time, self.settle_s - 1e-9))

    @property
    def cabinet_walk(self) -> float:
        """Planar distance the cabinet moved after the settle (start transient excluded), m."""
        return signals.planar_distance(self.cabinet_position[self._settled :])

    @property
    def cabinet_walk_start(self) -> float:
        """Planar distance the cabinet moved during the settle (the start transient), m."""
        return signals.planar_distance(self.cabinet_position[: self._settled + 1])

    def as_dict(self) -> dict[str, float]:
        out = {"speed_rpm": self.speed_rpm}
        for i, axis in enumerate(AXES):
            out[f"tub_amplitude_{axis}_m"] = float(self.tub_amplitude[i])
        for i, axis in enumerate(AXES):
            out[f"tub_rotation_amplitude_{axis}_rad"] = float(self.tub_rotation_amplitude[i])
        settled = self._settled
        out["cabinet_walk_m"] = self.cabinet_walk
        out["cabinet_yaw_rad"] = float(self.cabinet_yaw[-1] - self.cabinet_yaw[settled])
        out["start_walk_m"] = self.cabinet_walk_start
        out["start_yaw_rad"] = float(self.cabinet_yaw[settled] - self.cabinet_yaw[0])
        out["settle_s"] = self.settle_s
        return out


def run_constant_speed(
    params: MachineParams,
    speed_rpm: float,
    *,
    constraints: Constraints = FULL,
    settle_s: float = 4.0,
    measure_revolutions: int = 20,
    min_measure_s: float = 1.0,
    check_walls: bool = True,
) -> SteadyState:
    """Spin the drum at ``speed_rpm`` from home and measure the steady response.

    The one stepping loop (:class:`~washsim3d.sim.simulation.Simulation`, drum held by its
    servo, a sample every physics step) with its watchdog: raises
    :class:`~washsim3d.errors.SimulationDiverged` on any physics fault (``check_walls``: the
    tub passing through the cabinet is one, see Simulation).
    """
    dt = params.physics.timestep
    omega = speed_rpm * RPM
    period = 2.0 * math.pi / omega
    revolutions = max(measure_revolutions, math.ceil(min_measure_s / period))
    n_settle = int(round(settle_s / dt))
    n = n_settle + int(round(revolutions * period / dt))
    sim = Simulation(
        params, constraints=constraints, hold_rpm=speed_rpm, sample_dt=dt, check_walls=check_walls
    )
    trajectory = sim.run(n * dt)
    after_start = slice(1, None)  # the samples after each step (t = dt ... n dt)
    time = trajectory["time"][after_start]
    tub = trajectory["tub_displacement_m"][after_start]
    rot = trajectory["tub_rotation_rad"][after_start]
    window = slice(n_settle, n)
    amp = np.array([harmonic_amplitude(time[window], tub[window, k], omega)[0] for k in range(3)])
    rot_amp = np.array([harmonic_amplitude(time[window], rot[window, k], omega)[0] for k in range(3)])
    return SteadyState(
        speed_rpm=speed_rpm,
        tub_amplitude=amp,
        tub_rotation_amplitude=rot_amp,
        time=time,
        tub_displacement=tub,
        cabinet_position=trajectory["cabinet_position_m"][after_start],
        cabinet_yaw=trajectory["cabinet_yaw_rad"][after_start],
        settle_s=settle_s,
    )


MAX_SETTLE_S = 3600.0
"""s: the longest ``spin --settle-s`` (an hour of simulated time)."""


def check_spin(*, speed_rpm: float, settle_s: float) -> None:
    """The ``spin`` options: below 1 rpm a revolution takes a minute (the run is revolutions
    long); above the rated maximum the model is not meant to hold."""
    if not 1.0 <= speed_rpm <= MAX_SPEED_RPM:
        raise InputError("--speed-rpm", speed_rpm, f"a number > 0 (rpm): from 1 to {MAX_SPEED_RPM:g} rpm")
    if not 0.0 <= settle_s <= MAX_SETTLE_S:
        raise InputError("--settle-s", settle_s, f"a number >= 0 (s), at most {MAX_SETTLE_S:g} s")


def spin(params: MachineParams, *, speed_rpm: float, settle_s: float) -> dict[str, float]:
    """``washsim3d spin``: the machine held at ``speed_rpm`` (:func:`run_constant_speed`)
    beside the SDOF twin's amplitude and F_rsf (:func:`washsim3d.sdof.steady_state`: eqs.
    2.5 and 2.14, the describing function for friction dampers); a flat row (m,
    rad, N, s)."""
    from washsim3d import sdof

    steady = run_constant_speed(params, speed_rpm, settle_s=settle_s)
    row = steady.as_dict()
    p = params.to_sdof()
    omega = speed_rpm * RPM
    twin = sdof.steady_state(omega, p)  # the one SDOF twin (describing function for friction)
    row["sdof_amplitude_m"] = float(twin.amplitude_m)
    row["sdof_f_rsf_n"] = float(twin.f_rsf_n)
    row["duration_s"] = float(steady.time[-1])
    return row


def table(row: dict[str, float], *, params: MachineParams) -> list[str]:
    """The lines ``washsim3d spin`` prints for :func:`spin`'s row (mm, mrad, N)."""
    measured = row["duration_s"] - row["settle_s"]
    return [
        f"drum held at {row['speed_rpm']:g} rpm for {row['duration_s']:.2f} s "
        f"(mu = {params.floor.friction:g}, m_u = {params.load.unbalance_moment:.3f} kg m)",
        "tub amplitude [mm]     x {:.3f}   y {:.3f}   z {:.3f}".format(
            *(row[f"tub_amplitude_{axis}_m"] * 1e3 for axis in AXES)
        ),
        f"SDOF amplitude [mm]    {row['sdof_amplitude_m'] * 1e3:.3f} (eq. 2.5)",
        f"cabinet walk [mm]      {row['cabinet_walk_m'] * 1e3:.3f}   "
        f"yaw [mrad] {row['cabinet_yaw_rad'] * 1e3:.3f}   (the last {measured:.2f} s, after the settle:"
        f" {row['cabinet_walk_m'] / measured * 1e3:.3g} mm/s)",
        f"start transient [mm]   {row['start_walk_m'] * 1e3:.3f}   "
        f"yaw [mrad] {row['start_yaw_rad'] * 1e3:.3f}   (the first {row['settle_s']:g} s: the drum"
        " starts at full speed from rest)",
        f"SDOF F_rsf [N]         {row['sdof_f_rsf_n']:.1f} (eq. 2.14; < 0 predicts sliding)",
    ]
