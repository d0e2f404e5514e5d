"""The first simulation path: the drum held at a constant speed until steady state.

The drum's speed servo holds omega; after ``settle_s`` the tub displacement, its rotation
and the cabinet's motion on the floor are recorded, and the steady amplitudes are the
omega-harmonic of each signal over a whole number of revolutions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from washsim3d import metrics
from washsim3d.health import check_health
from washsim3d.params import MachineParams
from washsim3d.physics import Washer
from washsim3d.sdof import harmonic_amplitude
from washsim3d.units import RPM

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class SteadyState:
    """Steady response at one drum speed.

    ``tub_amplitude`` (m) and ``tub_rotation_amplitude`` (rad) are per axis (x, y, z) of
    the cabinet frame; the cabinet values are its motion on the floor over the whole run.
    ``time`` (s), ``tub_displacement`` (n, 3) m, ``cabinet_position`` (n, 3) m and
    ``cabinet_yaw`` (n,) rad are the recorded series (one sample per step).
    """

    speed_rpm: float
    tub_amplitude: np.ndarray
    tub_rotation_amplitude: np.ndarray
    time: np.ndarray
    tub_displacement: np.ndarray
    cabinet_position: np.ndarray
    cabinet_yaw: np.ndarray

    @property
    def cabinet_walk(self) -> float:
        """Planar distance the cabinet moved from its start, m."""
        return metrics.planar_distance(self.cabinet_position)

    def as_dict(self) -> dict[str, float]:
        out = {"speed_rpm": self.speed_rpm}
        for i, axis in enumerate(AXES):
            out[f"tub_amplitude_{axis}_m"] = float(self.tub_amplitude[i])
        for i, axis in enumerate(AXES):
            out[f"tub_rotation_amplitude_{axis}_rad"] = float(self.tub_rotation_amplitude[i])
        out["cabinet_walk_m"] = self.cabinet_walk
        out["cabinet_yaw_rad"] = float(self.cabinet_yaw[-1] - self.cabinet_yaw[0])
        return out


def run_constant_speed(
    model: mujoco.MjModel,
    speed_rpm: float,
    *,
    settle_s: float = 4.0,
    measure_revolutions: int = 20,
    min_measure_s: float = 1.0,
) -> SteadyState:
    """Spin the drum at ``speed_rpm`` from home and measure the steady response.

    Raises :class:`SimulationDiverged` if the state becomes non-finite or MuJoCo warns.
    """
    washer = Washer(model)
    washer.reset_home()
    omega = speed_rpm * RPM
    data = washer.data
    washer.set_drum_speed(omega)  # start at speed: only the suspension transient remains
    washer.hold_drum_speed(omega)
    dt = model.opt.timestep
    period = 2.0 * math.pi / omega
    revolutions = max(measure_revolutions, math.ceil(min_measure_s / period))
    n_settle = int(round(settle_s / dt))
    n_measure = int(round(revolutions * period / dt))
    n = n_settle + n_measure
    time = np.empty(n)
    tub = np.empty((n, 3))
    rot = np.empty((n, 3))
    cab = np.empty((n, 3))
    yaw = np.empty(n)
    last_good = data.time
    for i in range(n):
        mujoco.mj_step(model, data)
        time[i] = data.time
        tub[i] = washer.tub_displacement()
        rot[i] = washer.tub_rotation()
        cab[i] = washer.cabinet_position()
        yaw[i] = washer.cabinet_yaw()
        if i % 256 == 0:
            check_health(model, data, last_good=last_good)
            last_good = data.time
    check_health(model, data, last_good=last_good)
    window = slice(n_settle, n)
    amp = np.array([harmonic_amplitude(time[window], tub[window, k], omega)[0] for k in range(3)])
    rot_amp = np.array([harmonic_amplitude(time[window], rot[window, k], omega)[0] for k in range(3)])
    return SteadyState(
        speed_rpm=speed_rpm,
        tub_amplitude=amp,
        tub_rotation_amplitude=rot_amp,
        time=time,
        tub_displacement=tub,
        cabinet_position=cab,
        cabinet_yaw=yaw,
    )


def spin(params: MachineParams, *, speed_rpm: float, settle_s: float) -> dict[str, float]:
    """``washsim3d spin``: the machine held at ``speed_rpm`` (:func:`run_constant_speed`)
    beside the SDOF reduction's amplitude (eq. 2.5) and F_rsf (eq. 2.14); a flat row (m,
    rad, N, s)."""
    from washsim3d import sdof
    from washsim3d.model import build_model

    steady = run_constant_speed(build_model(params), speed_rpm, settle_s=settle_s)
    row = steady.as_dict()
    p = params.to_sdof()
    omega = speed_rpm * RPM
    row["sdof_amplitude_m"] = float(sdof.amplitude(omega, p))
    row["sdof_f_rsf_n"] = float(sdof.resistive_sliding_force(omega, p))
    row["duration_s"] = float(steady.time[-1])
    return row


def table(row: dict[str, float], *, params: MachineParams) -> list[str]:
    """The lines ``washsim3d spin`` prints for :func:`spin`'s row (mm, mrad, N)."""
    return [
        f"drum held at {row['speed_rpm']:g} rpm for {row['duration_s']:.2f} s ({params.name}, "
        f"mu = {params.floor.friction:g}, m_u = {params.load.unbalance_moment:.3f} kg m)",
        "tub amplitude [mm]     x {:.3f}   y {:.3f}   z {:.3f}".format(
            *(row[f"tub_amplitude_{axis}_m"] * 1e3 for axis in AXES)
        ),
        f"SDOF amplitude [mm]    {row['sdof_amplitude_m'] * 1e3:.3f} (eq. 2.5)",
        f"cabinet walk [mm]      {row['cabinet_walk_m'] * 1e3:.3f}   "
        f"yaw [mrad] {row['cabinet_yaw_rad'] * 1e3:.3f}",
        f"SDOF F_rsf [N]         {row['sdof_f_rsf_n']:.1f} (eq. 2.14; < 0 predicts sliding)",
    ]
