"""Signal primitives of a trajectory: the derived time series that every reader uses.

The one home of walk_series, walk_distance, transmitted_forces, sliding_margin (with each
foot's own mu), the foot states (loaded, sliding, lift-off classes) and the slip onsets:
the summary, the recording, the controller comparison, the figures and the constant-speed
path call these rather than keep their own formulas. It reads only recorded signals (a
Trajectory and the machine's parameters), never the MjModel.
"""

from __future__ import annotations

import numpy as np

from washsim3d.machine import names
from washsim3d.machine.params import MachineParams
from washsim3d.trajectory import Trajectory

LOADED_N = 1.0
"""N: a foot with less normal force than this is off the floor."""
SLIDE_WINDOW_S = 0.5
SLIDE_RANGE_M = 5e-4
"""A foot slides when its floor position spans more than 0.5 mm within 0.5 s: soft-contact
elastic give under the largest loads is about 0.1 mm, so this is sliding, not compliance."""


def _rolling_range(values: np.ndarray, window: int) -> np.ndarray:
    """max - min of each trailing window of ``window`` samples (first windows shorter)."""
    n = len(values)
    out = np.zeros(n)
    if n == 0:
        return out
    view = np.lib.stride_tricks.sliding_window_view(np.pad(values, (window - 1, 0), mode="edge"), window)
    out[:] = view.max(axis=1) - view.min(axis=1)
    return out


def walk_series(trajectory: Trajectory) -> np.ndarray:
    """The cabinet's planar distance from its start at each sample, (n,) m."""
    xy = trajectory["cabinet_position_m"][:, :2]
    return np.linalg.norm(xy - xy[0], axis=1)


def planar_distance(position: np.ndarray) -> float:
    """Planar (x, y) distance between the first and the last of positions (n, >= 2), m."""
    return float(np.linalg.norm(position[-1, :2] - position[0, :2]))


def walk_distance(trajectory: Trajectory) -> float:
    """The walk: the cabinet's planar distance from its start at the last sample, m."""
    return planar_distance(trajectory["cabinet_position_m"])


def transmitted_forces(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Forces of the suspension into the cabinet, each (n,) N: f_ver = |F_z(t) - F_z(0)|, the
    dynamic vertical force (the static weight share, the first sample, is the home value),
    and f_hor = |F_xy(t)|."""
    force = trajectory["suspension_force_n"]
    f_ver = np.abs(force[:, 2] - force[0, 2])
    f_hor = np.linalg.norm(force[:, :2], axis=1)
    return f_ver, f_hor


def foot_friction(params: MachineParams) -> np.ndarray:
    """Each foot's friction coefficient mu_i (order names.FEET), (4,)."""
    return np.array([params.floor.foot_friction(i) for i in range(len(names.FEET))])


def sliding_margin(trajectory: Trajectory, params: MachineParams) -> np.ndarray:
    """The resistive sliding margin measured at the feet, (n,) N (> 0: the floor holds):
    F_rsf = sum_i mu_i N_i - |sum_i F_xy,i|, with each foot's own mu_i (foot_friction)."""
    feet = trajectory["foot_force_n"]
    mu = foot_friction(params)
    return (feet[:, :, 2] * mu).sum(axis=1) - np.linalg.norm(feet[:, :, :2].sum(axis=1), axis=1)


def floor_friction(trajectory: Trajectory) -> np.ndarray:
    """The floor friction force the feet carry: |sum_i F_xy,i| of the floor's forces on the
    feet, (n,) N (what holds the cabinet against the suspension's horizontal force and
    the cabinet's own inertia)."""
    return np.linalg.norm(trajectory["foot_force_n"][:, :, :2].sum(axis=1), axis=1)


def normal_force_residual(trajectory: Trajectory, params: MachineParams) -> np.ndarray:
    """Sum of the feet's normal forces minus its rigid-statics value, (n,) N:
    sum_i N_i - (m_cabinet g - F_susp,z), with F_susp the force of the springs, dampers and
    bellows on the cabinet (negative z: it pulls the cabinet down). Zero while the cabinet
    sits still on rigid feet; tub strikes (forces on the walls, not through the suspension)
    and the cabinet's own vertical acceleration also appear in it, as does the soft
    contact's chatter while the feet slide (fidelity review 1b)."""
    weight = params.cabinet.mass * params.physics.gravity
    total = trajectory["foot_force_n"][:, :, 2].sum(axis=1)
    return total - (weight - trajectory["suspension_force_n"][:, 2])


CHATTER_FRACTION = 0.05
"""Contact chatter: |normal_force_residual| above 5 % of the machine's weight. While nothing
slides the residual stays within 0.1 N (fidelity review 1b: rigid statics hold); 5 % of W
(38 N for the thesis machine) is above the cabinet's own inertia under its largest
vibration (16 kg x 0.1 mm x (105 rad/s)^2 = 18 N at 1000 rpm) and below the 104-131 N rms
the review measured while the feet chatter."""
SLIP_SPEED_M_S = 1e-3
"""m/s: the cabinet slips when a point of it moves faster than this on average over the
trailing SLIDE_WINDOW_S (0.5 mm in 0.5 s, SLIDE_RANGE_M): the soft contact's elastic give
(about 0.1 mm, vibrating at 1x) averages to at most 2 x 0.1 mm / 0.5 s = 0.4 mm/s over the
window, so only a net drift passes it."""


def _trailing_rate(values: np.ndarray, window: int, dt: float) -> np.ndarray:
    """(values[k] - values[k - window]) / (window dt) along the first axis (the first
    windows against sample 0), (n, ...) per second."""
    lagged = np.concatenate([np.repeat(values[:1], window, axis=0), values[:-window]])[: len(values)]
    return (values - lagged) / (window * dt)


def _onset(mask: np.ndarray, trajectory: Trajectory, prefix: str) -> dict[str, float | None]:
    """The first sample of ``mask``: its time (s), program speed and drum speed (rpm)."""
    if not mask.any():
        return {f"{prefix}_s": None, f"{prefix}_program_rpm": None, f"{prefix}_rpm": None}
    first = int(np.argmax(mask))
    return {
        f"{prefix}_s": float(trajectory["time"][first]),
        f"{prefix}_program_rpm": float(abs(trajectory["reference_rpm"][first])),
        f"{prefix}_rpm": float(abs(trajectory["drum_speed_rpm"][first])),
    }


def slip_onsets(trajectory: Trajectory) -> dict[str, float | None]:
    """Yaw and translational slip onsets, each with time (s), program and drum speed (rpm).

    Translational slip: the cabinet centre's mean planar speed over the trailing
    SLIDE_WINDOW_S exceeds SLIP_SPEED_M_S. Yaw slip: its mean yaw rate over the same window
    exceeds SLIP_SPEED_M_S / r, r the feet's mean distance from the centre at the start,
    i.e. the feet move faster than SLIP_SPEED_M_S about the centre. In 3D yaw slip can start
    first (Papadopoulos & Papadimitriou 2001)."""
    time = trajectory["time"]
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 1.0
    window = max(1, int(round(SLIDE_WINDOW_S / dt)))
    xy = trajectory["cabinet_position_m"][:, :2]
    yaw = np.unwrap(trajectory["cabinet_yaw_rad"])
    feet = trajectory["foot_pos_m"][0, :, :2]
    radius = float(np.mean(np.linalg.norm(feet - xy[0], axis=1)))
    speed = np.linalg.norm(_trailing_rate(xy, window, dt), axis=1)
    yaw_rate = np.abs(_trailing_rate(yaw, window, dt))
    return {
        **_onset(yaw_rate * radius > SLIP_SPEED_M_S, trajectory, "first_yaw_slip"),
        **_onset(speed > SLIP_SPEED_M_S, trajectory, "first_translational_slip"),
    }


def lift_off_classes(trajectory: Trajectory, params: MachineParams) -> dict[str, np.ndarray]:
    """Each sample's lift-off class, boolean (n,) each: ``hop`` all four feet off
    (normal force below LOADED_N), ``rocking`` some but not all off (one side unloads once a
    revolution while the cabinet rocks on the other), ``chatter`` |normal_force_residual|
    above CHATTER_FRACTION of the machine's weight (may coincide with either)."""
    off = trajectory["foot_force_n"][:, :, 2] <= LOADED_N
    weight = params.machine_mass * params.physics.gravity
    return {
        "hop": off.all(axis=1),
        "rocking": off.any(axis=1) & ~off.all(axis=1),
        "chatter": np.abs(normal_force_residual(trajectory, params)) > CHATTER_FRACTION * weight,
    }


def foot_slip_series(trajectory: Trajectory, *, initial: np.ndarray | None = None) -> np.ndarray:
    """Each foot's cumulative floor path while it is loaded (both samples of a step above
    LOADED_N), (n, 4) m, order names.FEET; its last row is ``foot_slip_m``. ``initial`` (4,) m:
    the path already walked at the first sample (a later part of a run, as a live recording
    computes it: the same sums in the same order as over the whole run)."""
    feet = trajectory["foot_pos_m"]
    loaded = trajectory["foot_force_n"][:, :, 2] > LOADED_N
    steps = np.linalg.norm(np.diff(feet[:, :, :2], axis=0), axis=2) * (loaded[1:] & loaded[:-1])
    first = np.zeros((1, feet.shape[1])) if initial is None else np.asarray(initial, dtype=float)[None]
    return np.cumsum(np.concatenate([first, steps]), axis=0)
