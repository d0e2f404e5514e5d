"""Windows of a trajectory and the 1x fits over them: revolution and program-step windows,
the 1x harmonic of the forces per window, F_hor / F_ver by speed and at the spin plateau
(ratios at the same instant or speed, never of two maxima of a run).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from washsim3d.trajectory import Trajectory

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
    return [{"speed_rpm": float(c), **_ratio_row(h, centre == c)} for c in np.unique(centre)]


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
