"""Walk and vibration metrics of a trajectory, measured directly on the 3D machine.

Walk is the cabinet's own motion on the floor (planar displacement, yaw, per-foot slip);
the forces into the cabinet are those of the springs, dampers and bellows; the resistive
sliding margin is measured at the feet (sum of mu_i N_i minus the net floor friction
force). Beside each, the SDOF twin's prediction (thesis eq. 2.14).

This module is the one home of the derived time-series quantities (walk_series,
walk_distance, transmitted_forces, sliding_margin with each foot's own mu): the summary,
the recording, the controller comparison, the figures and the constant-speed path all
call these rather than keep their own formulas. It reads only recorded signals (a
Trajectory and the machine's parameters), never the MjModel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from washsim3d import sdof
from washsim3d.inputs.programs import Program
from washsim3d.machine import names
from washsim3d.machine.geometry import tub_clearance
from washsim3d.machine.params import MachineParams
from washsim3d.trajectory import Trajectory
from washsim3d.units import RPM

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


def lift_off_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Time in each lift-off class (:func:`lift_off_classes`), s; ``lift_off_s`` is
    hop_s + rocking_s (any foot off); the residual's rms and largest magnitude, N."""
    time = trajectory["time"]
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    classes = lift_off_classes(trajectory, params)
    residual = normal_force_residual(trajectory, params)
    out = {f"{name}_s": float(np.sum(mask) * dt) for name, mask in classes.items()}
    out["lift_off_s"] = out["hop_s"] + out["rocking_s"]
    out["normal_force_residual_rms_n"] = float(np.sqrt(np.mean(residual**2))) if len(residual) else 0.0
    out["max_normal_force_residual_n"] = float(np.max(np.abs(residual))) if len(residual) else 0.0
    return out


RATIO_MIN_SAMPLES = 12
"""A 1x fit window spans whole revolutions and at least this many samples (3 unknowns each
for sin, cos and offset: 4 samples an unknown)."""
RATIO_MIN_S = 0.1
"""s: the shortest 1x fit window (2 revolutions at 1000 rpm: 12 samples at 10 ms)."""
SPIN_SETTLE_S = 1.0
"""s: the spin plateau's first second is left out (the drive settles after the ramp)."""


def revolution_windows(
    trajectory: Trajectory, *, min_samples: int = RATIO_MIN_SAMPLES
) -> list[tuple[int, int]]:
    """Consecutive sample windows [start, stop), each the fewest whole drum revolutions
    (by the drum angle's travel) holding at least ``min_samples`` samples and lasting at
    least RATIO_MIN_S (so the windows, and the fits, do not change with the sample rate);
    a tail shorter than that is left out."""
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(trajectory["drum_angle_rad"])))])
    time = trajectory["time"]
    windows, start, n = [], 0, len(travel)
    while start < n:
        revolutions = 1
        while True:
            # 1e-9 rad: a sample a rounding error short of the revolution closes it
            target = travel[start] + 2.0 * np.pi * revolutions - 1e-9
            stop = int(np.searchsorted(travel, target, side="left"))
            if stop >= n:
                return windows
            if stop - start >= min_samples and time[stop] - time[start] >= RATIO_MIN_S - 1e-12:
                break
            revolutions += 1
        windows.append((start, stop))
        start = stop
    return windows


def _fractional(cumulative: np.ndarray, value: float) -> float | None:
    """The fractional sample position where the non-decreasing ``cumulative`` (n,) reaches
    ``value``, linear within each interval; None beyond its last sample."""
    k = int(np.searchsorted(cumulative, value, side="left"))
    if k >= len(cumulative):
        return None
    if k == 0:
        return 0.0
    low, high = cumulative[k - 1], cumulative[k]
    return k - 1 + (value - low) / (high - low) if high > low else float(k)


def _interpolated(values: np.ndarray, position: float) -> np.ndarray:
    """Rows of ``values`` (n, ...) at a fractional sample position, linear within an interval."""
    k = int(position)
    f = position - k
    if f == 0.0 or k + 1 >= len(values):
        return values[k]
    return values[k] + f * (values[k + 1] - values[k])


def step_windows(trajectory: Trajectory) -> list[tuple[float, float]]:
    """Consecutive windows of whole drum revolutions, each the fewest lasting at least
    RATIO_MIN_S, as fractional sample positions (start, stop): a revolution ends between
    two samples where the drum angle's travel, linear in between, completes it. With the
    element step's 1x sums (spread over an interval as its travel is), a fit over such a
    window covers exactly whole revolutions at any sample rate."""
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(trajectory["drum_angle_rad"])))])
    time = trajectory["time"]
    windows: list[tuple[float, float]] = []
    start = 0.0
    while True:
        revolutions = 1
        while True:
            stop = _fractional(travel, float(_interpolated(travel, start)) + 2.0 * np.pi * revolutions)
            if stop is None:
                return windows
            if _interpolated(time, stop) - _interpolated(time, start) >= RATIO_MIN_S - 1e-12:
                break
            revolutions += 1
        windows.append((start, stop))
        start = stop


def _harmonic(angle: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Amplitudes of the 1x (drum angle) component of each column of ``values`` (k, m), (m,)."""
    basis = np.column_stack([np.sin(angle), np.cos(angle), np.ones_like(angle)])
    coefficients, *_ = np.linalg.lstsq(basis, values, rcond=None)
    return np.hypot(coefficients[0], coefficients[1])


def _harmonic_from_sums(basis: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Amplitudes of the 1x components from the element step's sums over a window: ``basis``
    (5,) the sums of 1, sin, cos, sin^2, sin cos; ``forces`` (m, 3) those of f, f sin, f cos
    per force: the least-squares fit f = a sin + b cos + c over every physics step of the
    window (the normal equations of :func:`_harmonic`'s basis), (m,)."""
    n, s, c, ss, sc = basis
    gram = np.array([[ss, sc, s], [sc, n - ss, c], [s, c, n]])
    rhs = forces[:, [1, 2, 0]].T  # (3, m): sums of f sin, f cos, f
    try:
        a, b, _ = np.linalg.solve(gram, rhs)
    except np.linalg.LinAlgError:  # a window of a standing drum
        return np.full(len(forces), np.nan)
    return np.hypot(a, b)


def harmonic_windows(
    trajectory: Trajectory, *, min_samples: int = RATIO_MIN_SAMPLES
) -> dict[str, np.ndarray]:
    """Same-instant 1x amplitudes per revolution window, (w,) each: ``start_s``, ``stop_s``
    (its bounds, s), ``time`` (its centre, s), ``speed_rpm`` (mean |drum speed|), ``f_ver``
    |F_z,1| and ``f_hor`` sqrt(|F_x,1|^2 + |F_y,1|^2) of the suspension force on the cabinet
    (N), ``floor`` the same for the floor's friction force on the feet (N).

    Where the run kept the element step's 1x sums (``harmonic_basis_sums``), each fit is
    over every physics step of exactly whole revolutions (:func:`step_windows`), so it does
    not depend on the sample rate (10 ms samples are 6 a revolution at 1000 rpm: the 5x and
    7x harmonics fold onto 1x); else over the samples of :func:`revolution_windows`."""
    time = trajectory["time"]
    rows = []
    if "harmonic_basis_sums" in trajectory.signals:
        travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(trajectory["drum_angle_rad"])))])
        basis = np.cumsum(trajectory["harmonic_basis_sums"], axis=0)  # row k: the steps up to sample k
        sums = np.cumsum(trajectory["harmonic_force_sums_n"], axis=0)
        for start, stop in step_windows(trajectory):
            t0, t1 = float(_interpolated(time, start)), float(_interpolated(time, stop))
            a = _harmonic_from_sums(
                _interpolated(basis, stop) - _interpolated(basis, start),
                _interpolated(sums, stop) - _interpolated(sums, start),
            )
            turned = float(_interpolated(travel, stop) - _interpolated(travel, start))
            rows.append((t0, t1, turned / (t1 - t0) * 30.0 / np.pi, a))
    else:
        angle = trajectory["drum_angle_rad"]
        force = trajectory["suspension_force_n"]
        friction = trajectory["foot_force_n"][:, :, :2].sum(axis=1)
        for start, stop in revolution_windows(trajectory, min_samples=min_samples):
            a = _harmonic(angle[start:stop], np.column_stack([force[start:stop], friction[start:stop]]))
            speed = float(np.mean(np.abs(trajectory["drum_speed_rpm"][start:stop])))
            rows.append((float(time[start]), float(time[stop]), speed, a))
    table = np.array(
        [
            (t0, t1, 0.5 * (t0 + t1), rpm, a[2], np.hypot(a[0], a[1]), np.hypot(a[3], a[4]))
            for t0, t1, rpm, a in rows
        ]
    ).reshape(-1, 7)
    keys = ("start_s", "stop_s", "time", "speed_rpm", "f_ver", "f_hor", "floor")
    return dict(zip(keys, table.T, strict=True))


def _ratio_row(h: dict[str, np.ndarray], inside: np.ndarray) -> dict[str, Any]:
    """The windows ``inside``: rms of their amplitudes (N) and F_hor / F_ver of those."""
    f_ver, f_hor, floor = (float(np.sqrt(np.mean(h[k][inside] ** 2))) for k in ("f_ver", "f_hor", "floor"))
    return {
        "windows": int(inside.sum()),
        "f_ver_1x_n": f_ver,
        "f_hor_1x_n": f_hor,
        "floor_friction_1x_n": floor,
        "f_hor_over_f_ver": f_hor / f_ver if f_ver > 0 else None,
    }


def force_ratio_by_speed(
    trajectory: Trajectory, *, bin_rpm: float = 50.0, min_samples: int = RATIO_MIN_SAMPLES
) -> list[dict[str, Any]]:
    """F_hor / F_ver per speed bin of width ``bin_rpm``, from same-instant 1x amplitudes
    (:func:`harmonic_windows`): each bin's rms of its windows' amplitudes (N) and their ratio,
    beside the floor friction force the feet carry. Bins are centred on multiples of
    ``bin_rpm`` (a plateau at a round speed sits in the middle of one), by each window's
    mean speed."""
    h = harmonic_windows(trajectory, min_samples=min_samples)
    centre = np.round(h["speed_rpm"] / bin_rpm) * bin_rpm
    return [
        {"speed_rpm": float(c), **_ratio_row(h, centre == c)} for c in np.unique(centre)
    ]


def spin_plateau(trajectory: Trajectory) -> np.ndarray:
    """The spin plateau, boolean (n,): the last stretch of samples whose program speed is
    within 1 % of its largest, after its first SPIN_SETTLE_S."""
    # NaN where the program gives no speed (the coast-down): never part of the plateau
    reference = np.nan_to_num(np.abs(trajectory["reference_rpm"]), nan=0.0)
    time = trajectory["time"]
    top = reference >= 0.99 * float(reference.max()) if len(reference) else reference > 0
    mask = np.zeros(len(reference), dtype=bool)
    if not top.any() or float(reference.max()) <= 0:
        return mask
    last = len(top) - 1 - int(np.argmax(top[::-1]))
    first = last
    while first > 0 and top[first - 1]:
        first -= 1
    mask[first : last + 1] = time[first : last + 1] >= time[first] + SPIN_SETTLE_S
    return mask


def spin_force_metrics(trajectory: Trajectory, *, min_samples: int = RATIO_MIN_SAMPLES) -> dict[str, Any]:
    """The spin plateau's (:func:`spin_plateau`) same-instant 1x forces (N) and their
    ratio ``f_hor_over_f_ver_spin``; None where the run has no plateau a revolution long."""
    mask = spin_plateau(trajectory)
    keys = ("f_ver_1x_n", "f_hor_1x_n", "floor_friction_1x_n", "f_hor_over_f_ver")
    out: dict[str, Any] = {"spin_rpm": None, "f_ver_spin_n": None, "f_hor_spin_n": None}
    out.update({"floor_friction_spin_n": None, "f_hor_over_f_ver_spin": None})
    if mask.any():
        plateau = Trajectory(signals={k: v[mask] for k, v in trajectory.signals.items()})
        h = harmonic_windows(plateau, min_samples=min_samples)
        if len(h["time"]):
            row = _ratio_row(h, np.ones(len(h["time"]), dtype=bool))
            out = {
                "spin_rpm": float(np.mean(np.abs(plateau["reference_rpm"]))),
                "f_ver_spin_n": row[keys[0]],
                "f_hor_spin_n": row[keys[1]],
                "floor_friction_spin_n": row[keys[2]],
                "f_hor_over_f_ver_spin": row[keys[3]],
            }
    return out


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


def force_ratio_series(trajectory: Trajectory) -> np.ndarray:
    """F_hor / F_ver of each sample's revolution window (:func:`harmonic_windows`), (n,),
    NaN outside any window (or where F_ver's 1x amplitude is 0)."""
    time = trajectory["time"]
    out = np.full(len(time), np.nan)
    h = harmonic_windows(trajectory)
    for start, stop, f_ver, f_hor in zip(h["start_s"], h["stop_s"], h["f_ver"], h["f_hor"], strict=True):
        if f_ver > 0:
            out[(time >= start) & (time < stop)] = f_hor / f_ver
    return out


def events(trajectory: Trajectory, params: MachineParams) -> list[dict[str, Any]]:
    """The run's event onsets in time order, each {time_s, program_rpm, speed_rpm, event}:
    first slide, first yaw and translational slip, the first rocking, hop and chatter sample."""
    classes = lift_off_classes(trajectory, params)
    walk = walk_metrics(trajectory)
    masks: dict[str, np.ndarray] = {f"first {name}": mask for name, mask in classes.items()}
    found = []
    if walk["first_slide_s"] is not None:
        masks["first slide"] = trajectory["time"] >= walk["first_slide_s"]
    onsets = slip_onsets(trajectory)
    for kind in ("yaw", "translational"):
        if onsets[f"first_{kind}_slip_s"] is not None:
            masks[f"first {kind} slip"] = trajectory["time"] >= onsets[f"first_{kind}_slip_s"]
    for name, mask in masks.items():
        onset = _onset(mask, trajectory, "x")
        if onset["x_s"] is not None:
            found.append(
                {
                    "time_s": onset["x_s"],
                    "program_rpm": onset["x_program_rpm"],
                    "speed_rpm": onset["x_rpm"],
                    "event": name,
                }
            )
    return sorted(found, key=lambda e: e["time_s"])


def walk_metrics(trajectory: Trajectory) -> dict[str, Any]:
    """The cabinet's walk: displacement, yaw, path, per-foot slip, lift-off, first slide."""
    time = trajectory["time"]
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    xy = trajectory["cabinet_position_m"][:, :2]
    yaw = np.unwrap(trajectory["cabinet_yaw_rad"])
    feet = trajectory["foot_pos_m"]
    normal = trajectory["foot_force_n"][:, :, 2]
    loaded = normal > LOADED_N
    slip = []
    for i in range(len(names.FEET)):
        steps = np.linalg.norm(np.diff(feet[:, i, :2], axis=0), axis=1)
        slip.append(float(np.sum(steps * (loaded[1:, i] & loaded[:-1, i]))))
    window = max(1, int(round(SLIDE_WINDOW_S / dt))) if dt else 1
    sliding = np.zeros(len(time), dtype=bool)
    for i in range(len(names.FEET)):
        spans = np.maximum(_rolling_range(feet[:, i, 0], window), _rolling_range(feet[:, i, 1], window))
        sliding |= spans > SLIDE_RANGE_M
    first = int(np.argmax(sliding)) if sliding.any() else None
    off = ~loaded.all(axis=1)
    return {
        "walk_m": walk_distance(trajectory),
        "walk_path_m": float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))),
        "walk_yaw_rad": float(yaw[-1] - yaw[0]),
        "max_walk_yaw_rad": float(np.max(np.abs(yaw - yaw[0]))),
        "foot_slip_m": dict(zip(names.FEET, slip, strict=True)),
        "foot_min_normal_n": dict(zip(names.FEET, normal.min(axis=0).tolist(), strict=True)),
        "foot_max_normal_n": dict(zip(names.FEET, foot_normal_peaks(trajectory).tolist(), strict=True)),
        "lift_off_s": float(np.sum(off) * dt),
        "first_lift_off_s": float(time[np.argmax(off)]) if off.any() else None,
        "first_slide_s": float(time[first]) if first is not None else None,
        "first_slide_rpm": float(abs(trajectory["drum_speed_rpm"][first])) if first is not None else None,
        "first_slide_program_rpm": (
            float(abs(trajectory["reference_rpm"][first])) if first is not None else None
        ),
        "sliding_s": float(np.sum(sliding) * dt),
    }


def _peak(trajectory: Trajectory, sampled: np.ndarray, tracked: str) -> float:
    """The largest of a force's samples and, where the run tracked it at every physics step
    (signal ``tracked``), of its peaks between samples, N."""
    peak = float(sampled.max())
    if tracked in trajectory.signals:
        peak = max(peak, float(np.max(trajectory[tracked])))
    return peak


def foot_normal_peaks(trajectory: Trajectory) -> np.ndarray:
    """Each foot's largest normal force (order names.FEET), (4,) N: of the samples and,
    where the run tracked them (``foot_normal_peak_n``), of every physics step."""
    peaks = trajectory["foot_force_n"][:, :, 2].max(axis=0)
    if "foot_normal_peak_n" in trajectory.signals:
        peaks = np.maximum(peaks, trajectory["foot_normal_peak_n"].max(axis=0))
    return peaks


def force_peaks(trajectory: Trajectory) -> tuple[float, float]:
    """The largest dynamic vertical and horizontal force of the suspension into the cabinet
    (:func:`transmitted_forces`), over every physics step where the run tracked them, N."""
    f_ver, f_hor = transmitted_forces(trajectory)
    return _peak(trajectory, f_ver, "f_ver_peak_n"), _peak(trajectory, f_hor, "f_hor_peak_n")


def force_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Forces into the cabinet (dynamic vertical, horizontal: each its own maximum, at
    whatever speed, over every physics step where the run tracked them (else of the
    samples, within cos(pi / samples a revolution) of the peak), and of the 1x amplitudes
    per revolution window), the floor friction the feet carry, the measured sliding margin,
    the spin plateau's same-instant ratio (:func:`spin_force_metrics`) and the ratio per
    speed (:func:`force_ratio_by_speed`)."""
    max_f_ver, max_f_hor = force_peaks(trajectory)
    margin = sliding_margin(trajectory, params)
    h = harmonic_windows(trajectory)
    return {
        "max_f_ver_n": max_f_ver,
        "max_f_hor_n": max_f_hor,
        "max_f_ver_1x_n": float(np.nanmax(h["f_ver"])) if len(h["f_ver"]) else None,
        "max_f_hor_1x_n": float(np.nanmax(h["f_hor"])) if len(h["f_hor"]) else None,
        "max_floor_friction_n": _peak(trajectory, floor_friction(trajectory), "floor_friction_peak_n"),
        "min_f_rsf_measured_n": float(margin.min()),
        **spin_force_metrics(trajectory),
        "force_ratio_by_speed": force_ratio_by_speed(trajectory),
    }


STRIKE_FORCE_N = 20.0
"""N: a pad pushing harder than this is striking its wall. A free pad's own inertia under
the tub's largest accelerations (0.1 kg x about 50 m/s^2) stays below 5 N."""
STRIKES_LISTED = 50
"""summary.json lists at most this many strikes (the hardest ones, in time order)."""


def strikes(trajectory: Trajectory, params: MachineParams) -> list[dict[str, Any]]:
    """Every strike of the tub on a wall, in time order: a run of samples in which a pad
    facing that wall pushes more than STRIKE_FORCE_N. Each with its time (the sample of
    its peak, s), program and drum speed (rpm), wall, the pad pushing hardest, peak force (N, the wall's pads
    together at their sample peaks), impulse (N s, over the strike and the sample either
    side), deepest pad deflection (m) and penetration (m: how far the tub's outline went
    beyond the wall's inner face, 0 if never)."""
    if "bumper_force_n" not in trajectory.signals:
        return []
    force = trajectory["bumper_force_n"]
    impulse = trajectory["bumper_impulse_ns"]
    deflection = trajectory["bumper_deflection_m"]
    clearance = trajectory["wall_clearance_m"]
    time, n = trajectory["time"], len(trajectory["time"])
    out = []
    for w, wall in enumerate(names.WALLS):
        cols = [i for i, b in enumerate(names.BUMPERS) if names.bumper_wall(b) == wall]
        wall_force = force[:, cols].sum(axis=1)
        hit = (force[:, cols] > STRIKE_FORCE_N).any(axis=1)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], hit.astype(int), [0]])))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            peak = start + int(np.argmax(wall_force[start:stop]))
            lo, hi = max(start - 1, 0), min(stop + 1, n)
            hardest = cols[int(np.argmax(force[peak, cols]))]
            out.append(
                {
                    "time_s": float(time[peak]),
                    "program_rpm": float(trajectory["reference_rpm"][peak]),
                    "speed_rpm": float(abs(trajectory["drum_speed_rpm"][peak])),
                    "wall": wall,
                    "bumper": names.BUMPERS[hardest],
                    "peak_force_n": float(wall_force[peak]),
                    "impulse_ns": float(impulse[lo:hi, cols].sum()),
                    "deflection_m": float(deflection[start:stop, cols].max()),
                    "penetration_m": float(max(0.0, -clearance[start:stop, w].min())),
                    "duration_s": float(time[min(stop, n - 1)] - time[max(start - 1, 0)]),
                }
            )
    return sorted(out, key=lambda strike: strike["time_s"])


def max_tub_amplitude(trajectory: Trajectory) -> float:
    """The tub's largest amplitude hypot(y, z), m: of every physics step where the run
    tracked it between samples (``tub_peak_amplitude_m``), so it does not depend on the
    sample rate, and of the samples themselves."""
    disp = trajectory["tub_displacement_m"]
    sampled = float(np.max(np.hypot(disp[:, 1], disp[:, 2])))
    if "tub_peak_amplitude_m" in trajectory.signals:
        return max(sampled, float(np.max(trajectory["tub_peak_amplitude_m"])))
    return sampled


def vibration_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Tub amplitude, clearance to the walls' inner faces, and the strikes (:func:`strikes`):
    the STRIKES_LISTED hardest in time order, their count, the largest force and impulse."""
    disp = trajectory["tub_displacement_m"]
    clearance = tub_clearance(trajectory, params)
    found = strikes(trajectory, params)
    hardest = sorted(found, key=lambda strike: -strike["peak_force_n"])[:STRIKES_LISTED]
    return {
        "max_tub_amplitude_m": max_tub_amplitude(trajectory),
        "max_tub_displacement_m": dict(zip(("x", "y", "z"), np.abs(disp).max(axis=0).tolist(), strict=True)),
        "min_clearance_m": float(clearance.min()),
        "strike_count": len(found),
        "strikes": sorted(hardest, key=lambda strike: strike["time_s"]),
        "max_strike_force_n": max((x["peak_force_n"] for x in found), default=0.0),
        "max_strike_impulse_ns": max((x["impulse_ns"] for x in found), default=0.0),
    }


def by_segment(trajectory: Trajectory, program: Program) -> list[dict[str, Any]]:
    """Walk per program segment: where (which segment, which speeds) the cabinet moved."""
    time, xy = trajectory["time"], trajectory["cabinet_position_m"][:, :2]
    speed = np.abs(trajectory["drum_speed_rpm"])
    rows, start = [], 0.0
    for index, seg in enumerate(program.segments):
        end = start + seg.duration_s
        inside = (time >= start) & (time <= end)
        if inside.sum() >= 2:
            part = xy[inside]
            steps = np.linalg.norm(np.diff(part, axis=0), axis=1)
            rate = steps / np.diff(time[inside])
            rows.append(
                {
                    "segment": index,
                    "kind": seg.kind,
                    "start_s": start,
                    "end_s": end,
                    "speed_rpm_min": float(speed[inside].min()),
                    "speed_rpm_max": float(speed[inside].max()),
                    "walk_m": planar_distance(part),
                    "path_m": float(steps.sum()),
                    "fastest_walk_rpm": float(speed[inside][1:][np.argmax(rate)]) if len(rate) else None,
                }
            )
        start = end
    return rows


def sdof_comparison(
    trajectory: Trajectory, params: MachineParams, *, bin_rpm: float = 50.0
) -> dict[str, Any]:
    """The SDOF twin's F_rsf(w) beside the measured margin, per speed bin, and the speed at
    which the SDOF first predicts sliding along this run's speed history: by eq. 2.14
    (static weight) and by the dynamic criterion (the vertical force modulating the normal
    force). The twin is :func:`washsim3d.sdof.steady_state` of the machine's reduction: the
    thesis's closed forms for viscous dampers, the describing function for friction ones
    (the dampers' Coulomb level counted), the same numbers ``washsim3d sdof --params`` gives.
    ``sdof_peak_amplitude_m`` is the twin's largest steady amplitude along the run's speeds
    (at ``sdof_peak_amplitude_rpm``): its resonance amplitude where the run passes it."""
    p = params.to_sdof()
    speed = np.abs(trajectory["drum_speed_rpm"])
    margin = sliding_margin(trajectory, params)
    twin = sdof.steady_state(speed * RPM, p)
    predicted = np.atleast_1d(twin.f_rsf_n)
    dynamic = np.atleast_1d(twin.f_rsf_dynamic_n)
    amplitude = np.atleast_1d(twin.amplitude_m)
    negative = np.flatnonzero(predicted < 0)
    negative_dynamic = np.flatnonzero(dynamic < 0)
    rows = []
    top = float(speed.max()) if len(speed) else 0.0
    for low in np.arange(0.0, top + bin_rpm, bin_rpm):
        inside = (speed >= low) & (speed < low + bin_rpm)
        if inside.any():
            centre = low + bin_rpm / 2
            at_centre = sdof.steady_state(centre * RPM, p)
            rows.append(
                {
                    "speed_rpm": float(centre),
                    "sdof_f_rsf_n": float(at_centre.f_rsf_n),
                    "sdof_f_rsf_dynamic_n": float(at_centre.f_rsf_dynamic_n),
                    "measured_min_f_rsf_n": float(margin[inside].min()),
                }
            )
    time = trajectory["time"]
    peak = int(np.argmax(amplitude)) if amplitude.size else None
    return {
        "sdof_first_slide_rpm": float(speed[negative[0]]) if negative.size else None,
        "sdof_first_slide_s": float(time[negative[0]]) if negative.size else None,
        "sdof_dynamic_first_slide_rpm": float(speed[negative_dynamic[0]]) if negative_dynamic.size else None,
        "sdof_dynamic_first_slide_s": float(time[negative_dynamic[0]]) if negative_dynamic.size else None,
        "sdof_peak_amplitude_m": float(amplitude[peak]) if peak is not None else None,
        "sdof_peak_amplitude_rpm": float(speed[peak]) if peak is not None else None,
        "f_rsf_by_speed": rows,
    }


def explain(summary: dict[str, Any]) -> str:
    """Words for where the 3D machine and the SDOF prediction part ways."""
    first, predicted = summary.get("first_slide_rpm"), summary.get("sdof_first_slide_rpm")
    reasons = []
    ratio = summary.get("f_hor_over_f_ver_spin")
    if ratio is not None and abs(ratio - 0.25) > 0.05:
        reasons.append(
            f"at the spin the horizontal force is {ratio:.2f} of the vertical (the thesis assumes 0.25)"
        )
    if summary.get("rocking_s", 0) > 0:
        reasons.append(f"one side of the feet unloads for {summary['rocking_s']:.2f} s (rocking)")
    if summary.get("hop_s", 0) > 0:
        reasons.append(f"all four feet are off for {summary['hop_s']:.2f} s")
    if abs(summary.get("max_walk_yaw_rad", 0.0)) > 0.01:
        reasons.append(f"the cabinet yaws up to {summary['max_walk_yaw_rad']:.3f} rad")
    dynamic = summary.get("sdof_dynamic_first_slide_rpm")
    if dynamic is not None:
        reasons.append(f"with the normal force modulated the SDOF twin slides from {dynamic:.0f} rpm")
    if first is None and predicted is None:
        head = "neither the 3D machine nor the SDOF twin (eq. 2.14) slides"
    elif first is None:
        head = f"the SDOF twin predicts sliding from {predicted:.0f} rpm; the 3D machine does not slide"
    elif predicted is None:
        head = f"the 3D machine slides from {first:.0f} rpm; the SDOF twin (eq. 2.14) predicts no sliding"
    else:
        head = f"the 3D machine slides from {first:.0f} rpm, the SDOF twin predicts {predicted:.0f} rpm"
    return head + ("; " + "; ".join(reasons) if reasons else "")


def energy_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Energy of the actuators and the dampers over the run, from the samples (trapezoid):

    - ``actuator_energy_j``: the actuators' absolute mechanical work, the integral of
      sum_i |F_i v_i| (F_i = active_force / (2 cos lean), each damper's share along it;
      v_i its stroke velocity): what an actuator without energy recovery must handle;
    - ``actuator_power_w``: that work over the run's duration (mean |F v|, W);
    - ``actuator_net_energy_j``: the signed work sum_i F_i v_i (> 0: energy put in);
    - ``damper_energy_j``: the energy the dampers dissipate, the integral of their
      resistance (``damper_force_n``, the active share excluded) times their velocity.

    A sampled estimate: exact for forces that change slowly over ``sample_dt``; at
    sample_dt 10 ms the active window's frequencies (<= 5 Hz, 300 rpm) have >= 20 samples
    a cycle."""
    time = trajectory["time"]
    velocity = trajectory["damper_velocity_m_s"]
    share = trajectory["active_force_n"] / (2.0 * params.suspension.damper_vertical_cosine)
    actuator = share[:, None] * velocity
    dissipated = (trajectory["damper_force_n"] * velocity).sum(axis=1)
    duration = float(time[-1] - time[0]) if len(time) > 1 else 0.0
    absolute = float(np.trapezoid(np.abs(actuator).sum(axis=1), time)) if duration else 0.0
    return {
        "actuator_energy_j": absolute,
        "actuator_power_w": absolute / duration if duration else 0.0,
        "actuator_net_energy_j": float(np.trapezoid(actuator.sum(axis=1), time)) if duration else 0.0,
        "damper_energy_j": float(np.trapezoid(dissipated, time)) if duration else 0.0,
    }
