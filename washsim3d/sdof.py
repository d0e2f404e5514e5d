"""The thesis's single-degree-of-freedom twin (eqs. 2.2-2.14, 3.1-3.6).

Steady-state closed forms, time-domain integration of eq. 2.2 with any suspension force
law, and the reduction of a parameter set or a compiled 3D model to (M, k_eq, c_eq).
Speeds are in rad/s unless a name says ``_rpm``.

Over 500 lines because it is one concern, the SDOF twin, which every output must take from
one place (issue 22): its closed forms, the friction dampers' describing function (with a
free stroke) and Den Hartog's exact case, the time-domain integrator and the reduction.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from washsim3d.machine import names
from washsim3d.machine.params import SdofParams
from washsim3d.units import RPM  # (also sdof.RPM: callers' rad/s per rpm)


def frequency_ratio(omega: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """r = omega / omega_n (Table 2.1)."""
    return omega / p.natural_frequency


def amplitude(omega: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """Steady tub amplitude X, m (thesis eq. 2.5 with F_0 = m_u omega^2, eq. 2.3)."""
    r = frequency_ratio(omega, p)
    f0 = p.unbalance * omega**2
    return (f0 / p.stiffness) / np.sqrt((1.0 - r**2) ** 2 + (2.0 * p.damping_ratio * r) ** 2)


def phase(omega: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """Phase lag phi of x behind F(t), rad in [0, pi] (eq. 2.7, quadrant-correct arctan)."""
    r = frequency_ratio(omega, p)
    return np.arctan2(2.0 * p.damping_ratio * r, 1.0 - r**2)


def vertical_force(omega: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """Amplitude of the vertically transmitted force F_ver = c x' + k x, N (eq. 2.9)."""
    r = frequency_ratio(omega, p)
    two_zeta_r = 2.0 * p.damping_ratio * r
    return p.unbalance * omega**2 * np.sqrt(1.0 + two_zeta_r**2) / np.sqrt((1.0 - r**2) ** 2 + two_zeta_r**2)


def resistive_sliding_force(omega: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """F_rsf = mu W - F_hor with F_hor = 0.25 F_ver and W the machine weight, N (eqs. 2.13-2.14).

    The cabinet is predicted not to slide while F_rsf >= 0.
    """
    weight = p.machine_mass * p.gravity
    return p.friction * weight - p.horizontal_ratio * vertical_force(omega, p)


def resistive_sliding_force_dynamic(omega: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """The dynamic criterion, N: F_rsf,dyn = mu W - F_ver sqrt(h^2 + mu^2), h = horizontal_ratio.

    Eq. 2.14 keeps the static weight; here the vertical force also modulates the normal
    force. The unbalance force rotates, so the lateral force (h F_ver, the thesis's rule)
    is in quadrature with the vertical one: the floor holds at every instant while
    mu (W - F_ver cos wt) >= h F_ver |sin wt|, and the worst instant gives
    max_t (mu cos wt + h |sin wt|) = sqrt(h^2 + mu^2). With the thesis's h = 1/4 this is
    mu W - F_ver sqrt(1/16 + mu^2) (issue 15; fidelity review section 1c). The cabinet
    is predicted not to slide while it is >= 0; it is never above eq. 2.14's F_rsf.
    """
    return dynamic_sliding_margin(vertical_force(omega, p), p)


def dynamic_sliding_margin(f_ver: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """mu W - F_ver sqrt(h^2 + mu^2), N, for a transmitted 1x force amplitude ``f_ver`` (N):
    the dynamic criterion of :func:`resistive_sliding_force_dynamic` for any F_ver (e.g. the
    friction machine's describing-function force)."""
    weight = p.machine_mass * p.gravity
    lean = math.hypot(p.horizontal_ratio, p.friction)
    return p.friction * weight - lean * f_ver


def dynamic_factor(r: np.ndarray | float, zeta: float) -> np.ndarray | float:
    """H(r) = M X / m_u (eq. 3.5)."""
    return r**2 / np.sqrt((1.0 - r**2) ** 2 + (2.0 * zeta * r) ** 2)


def unbalance_from_amplitude(amplitude_m: float, mass: float, *, dynamic_factor_value: float = 1.0) -> float:
    """Estimate m_u = M X / H from a measured amplitude (eq. 3.5; H -> 1 at high speed).

    The thesis prints eq. 3.6 as m_u = 1/(M X); eq. 3.5 with H = 1 gives M X (errata).
    """
    return mass * amplitude_m / dynamic_factor_value


def sliding_margin(f_ver: np.ndarray | float, p: SdofParams) -> np.ndarray | float:
    """mu W - h F_ver, N (eq. 2.14, W the machine weight, h = horizontal_ratio) for a
    transmitted 1x force amplitude ``f_ver`` (N): eq. 2.14 for any F_ver (the friction
    machine's describing-function force, a time-domain twin's base force)."""
    return p.friction * p.machine_mass * p.gravity - p.horizontal_ratio * np.asarray(f_ver)


# --- the one SDOF twin: every machine's steady state ----------------------------------------


@dataclass(frozen=True)
class SdofSteady:
    """The SDOF twin's steady 1x state at ``omega`` (rad/s): the thesis's closed forms for a
    viscous machine, the describing function for one with a Coulomb level.

    Fields are floats for a scalar ``omega`` and arrays of its shape otherwise.
    ``amplitude_m`` X (m), ``phase_rad`` the lag of x behind the forcing, ``f_ver_n`` the 1x
    amplitude of the force into the base (N), ``f_rsf_n`` eq. 2.14's margin, ``f_rsf_dynamic_n``
    the dynamic criterion's (N; both < 0: slides), ``equivalent_damping_ns_per_m`` c (viscous)
    or c + 4 F_C / (pi omega X) (friction; inf where stuck), ``stuck`` True where the unbalance
    force m_u omega^2 does not overcome the friction's first harmonic 4 F_C / pi (X = 0; the
    whole unbalance force then reaches the base)."""

    omega: np.ndarray | float
    amplitude_m: np.ndarray | float
    phase_rad: np.ndarray | float
    f_ver_n: np.ndarray | float
    f_rsf_n: np.ndarray | float
    f_rsf_dynamic_n: np.ndarray | float
    equivalent_damping_ns_per_m: np.ndarray | float
    stuck: np.ndarray | bool


def steady_state(omega: np.ndarray | float, p: SdofParams) -> SdofSteady:
    """The one SDOF twin every output uses (``sdof``, ``summary.json``, the walk map, ``spin``,
    ``compare-controllers``, ``check``): the steady state at ``omega`` (rad/s, scalar or
    array) of M x'' + c x' + F_C sign x' + k x = m_u omega^2 sin omega t.

    - ``p.damper_friction`` == 0 (viscous): thesis eqs. 2.5 (X), 2.7 (phase), 2.9 (F_ver) and
      2.14 (F_rsf), and the dynamic criterion (:func:`dynamic_sliding_margin`);
    - ``p.damper_friction`` > 0 (dry-friction dampers, eq. 2.1): the describing function
      (:func:`friction_steady`, c_eq = c + 4 F_C / (pi omega X) solved with X), eq. 2.7 and
      eq. 2.14 with that c_eq and its transmitted force; stuck speeds pass m_u omega^2 whole.
    """
    scalar = np.ndim(omega) == 0
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if p.damper_friction > 0:
        if p.damper_free_stroke > 0:  # never stuck: the stops are reached each cycle
            x, c_eq, f_ver = _free_stroke_steady(w, p)
            stuck = np.zeros(w.shape, dtype=bool)
        else:
            states = [friction_steady(float(wi), p) for wi in w]
            stuck = np.array([s.stuck for s in states])
            x = np.array([s.amplitude_m for s in states])
            c_eq = np.array([s.equivalent_damping for s in states])
            f_ver = np.where(stuck, p.unbalance * w**2, [s.vertical_force_n for s in states])
        d = p.stiffness - p.mass * w**2
        with np.errstate(invalid="ignore"):
            phi = np.where(stuck, 0.0, np.arctan2(w * np.where(stuck, 0.0, c_eq), d))
    else:
        stuck = np.zeros(w.shape, dtype=bool)
        x = np.asarray(amplitude(w, p), dtype=float)
        phi = np.asarray(phase(w, p), dtype=float)
        f_ver = np.asarray(vertical_force(w, p), dtype=float)
        c_eq = np.full(w.shape, p.damping)
    f_rsf = np.asarray(sliding_margin(f_ver, p), dtype=float)
    f_dyn = np.asarray(dynamic_sliding_margin(f_ver, p), dtype=float)

    def out(a: np.ndarray) -> np.ndarray | float:
        return a.item() if scalar else a

    return SdofSteady(
        omega=out(w),
        amplitude_m=out(x),
        phase_rad=out(phi),
        f_ver_n=out(f_ver),
        f_rsf_n=out(f_rsf),
        f_rsf_dynamic_n=out(f_dyn),
        equivalent_damping_ns_per_m=out(c_eq),
        stuck=bool(stuck[0]) if scalar else stuck,
    )


def first_slide_rpm(p: SdofParams, speeds_rpm: np.ndarray, *, dynamic: bool = False) -> float | None:
    """Lowest speed of ``speeds_rpm`` (rpm, in the order given: a grid or a run's speed
    history; its sign ignored) where the SDOF twin (:func:`steady_state`) predicts sliding,
    F_rsf < 0 by eq. 2.14 (``dynamic`` False) or by the dynamic criterion (True); None if it
    never does."""
    speeds = np.abs(np.asarray(speeds_rpm, dtype=float))
    first = _first_negative(p, speeds * RPM, dynamic=dynamic)
    return None if first is None else float(speeds[first])


def _first_negative(p: SdofParams, omega: np.ndarray, *, dynamic: bool) -> int | None:
    """Index of the first speed of ``omega`` (rad/s) where the twin's margin is < 0, or None."""
    if omega.size == 0:
        return None
    s = steady_state(omega, p)
    negative = np.flatnonzero(np.atleast_1d(s.f_rsf_dynamic_n if dynamic else s.f_rsf_n) < 0.0)
    return int(negative[0]) if negative.size else None


def critical_unbalance(omega: float, p: SdofParams, *, dynamic: bool = False) -> float:
    """The unbalance m_u (kg m) at which the SDOF twin's F_rsf at ``omega`` (rad/s) is 0 (eq.
    2.14, or the dynamic criterion): above it the twin slides. Bisection on
    :func:`steady_state` (F_ver rises with m_u for viscous and friction machines alike);
    inf where even 1000 kg m does not slide it."""
    from dataclasses import replace

    def margin(mu: float) -> float:
        s = steady_state(omega, replace(p, unbalance=mu))
        return float(s.f_rsf_dynamic_n if dynamic else s.f_rsf_n)

    if margin(0.0) < 0.0:
        return 0.0
    low, high = 0.0, 1e-3
    while margin(high) >= 0.0:
        low, high = high, 2.0 * high
        if high > 1e3:
            return math.inf
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if margin(mid) >= 0.0 else (low, mid)
    return 0.5 * (low + high)


def first_sliding_speed(p: SdofParams, speeds: np.ndarray) -> float | None:
    """Lowest speed on the grid ``speeds`` (rad/s, ascending) where the SDOF twin's F_rsf
    (eq. 2.14, :func:`steady_state`) < 0, or None."""
    speeds = np.asarray(speeds, dtype=float)
    first = _first_negative(p, speeds, dynamic=False)
    return None if first is None else float(speeds[first])


def first_sliding_speed_dynamic(p: SdofParams, speeds: np.ndarray) -> float | None:
    """Lowest speed on the grid ``speeds`` (rad/s, ascending) where the SDOF twin's F_rsf,dyn
    (:func:`steady_state`) < 0, or None."""
    speeds = np.asarray(speeds, dtype=float)
    first = _first_negative(p, speeds, dynamic=True)
    return None if first is None else float(speeds[first])


# --- time domain --------------------------------------------------------------------------

SuspensionForce = Callable[[float, float, float], float]
"""f(t, x, v) -> force of the suspension on the mass, N (positive up)."""


def linear_suspension(p: SdofParams) -> SuspensionForce:
    """The eq. 2.2 law: -(c_eq v + k_eq x)."""
    return lambda t, x, v: -(p.damping * v + p.stiffness * x)


@dataclass(frozen=True)
class SdofTrajectory:
    """Time series of the SDOF twin: time (s), x (m), v (m/s), suspension force (N)."""

    time: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    suspension_force: np.ndarray


def integrate(
    p: SdofParams,
    *,
    omega: float,
    duration: float,
    force: SuspensionForce | None = None,
    samples_per_cycle: int = 200,
    rtol: float = 1e-10,
    atol: float = 1e-13,
) -> SdofTrajectory:
    """Integrate eq. 2.2, M x'' = f(t, x, v) + m_u omega^2 sin(omega t), from rest.

    ``force`` is any suspension law (default: the linear one of eq. 2.2); solved with
    scipy's DOP853 at tight tolerances and sampled ``samples_per_cycle`` times a cycle.
    """
    law = force if force is not None else linear_suspension(p)
    f0 = p.unbalance * omega**2

    def rhs(t: float, y: np.ndarray) -> list[float]:
        x, v = y
        return [v, (law(t, x, v) + f0 * math.sin(omega * t)) / p.mass]

    period = 2.0 * math.pi / omega if omega > 0 else duration
    n = max(int(duration / period * samples_per_cycle), 2)
    t_eval = np.linspace(0.0, duration, n + 1)
    sol = solve_ivp(rhs, (0.0, duration), [0.0, 0.0], method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
    x, v = sol.y
    f = np.array([law(t, xi, vi) for t, xi, vi in zip(sol.t, x, v, strict=True)])
    return SdofTrajectory(time=sol.t, displacement=x, velocity=v, suspension_force=f)


def harmonic_amplitude(time: np.ndarray, signal: np.ndarray, omega: float) -> tuple[float, float]:
    """Amplitude and phase of the omega-component of ``signal`` (least squares with offset).

    Use over a whole number of periods; returns (amplitude, phase of a sin(omega t + phase)).
    """
    basis = np.column_stack([np.sin(omega * time), np.cos(omega * time), np.ones_like(time)])
    (a, b, _), *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return float(math.hypot(a, b)), float(math.atan2(b, a))


# --- reduction of a compiled 3D model -----------------------------------------------------


def reduce_model(model: mujoco.MjModel, *, step: float = 1e-6) -> SdofParams:
    """(M, k_eq, c_eq, m_u, machine mass, mu) of a compiled washer, by linearisation at home.

    M is the tub_z diagonal of the mass matrix; k_eq and c_eq are central differences of
    the passive generalised force on tub_z with respect to its position and velocity, so
    every spring, damper and bellows (and their geometry) counts.
    """
    data = mujoco.MjData(model)
    z = model.joint(names.TUB_SLIDES[2])
    qadr, vadr = int(z.qposadr[0]), int(z.dofadr[0])

    def passive(dq: float = 0.0, dv: float = 0.0) -> float:
        mujoco.mj_resetDataKeyframe(model, data, 0)
        data.qpos[qadr] += dq
        data.qvel[vadr] += dv
        mujoco.mj_forward(model, data)
        return float(data.qfrc_passive[vadr])

    stiffness = -(passive(dq=step) - passive(dq=-step)) / (2.0 * step)
    damping = -(passive(dv=step) - passive(dv=-step)) / (2.0 * step)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    unbalance = model.body(names.UNBALANCE)
    radius = float(np.linalg.norm(unbalance.pos[1:]))
    feet = [model.geom(f) for f in names.FEET]
    return SdofParams(
        mass=float(full[vadr, vadr]),
        stiffness=stiffness,
        damping=damping,
        unbalance=float(unbalance.mass[0]) * radius,
        machine_mass=float(model.body_subtreemass[model.body(names.CABINET).id]),
        friction=float(np.mean([f.friction[0] for f in feet])),
        gravity=float(-model.opt.gravity[2]) or 9.81,
    )


def optimum_damping(
    omega: np.ndarray,
    p: SdofParams,
    *,
    margin_n: float = 50.0,
    damping_range: tuple[float, float] = (100.0, 3000.0),
) -> np.ndarray:
    """Speed-scheduled damping of Tuerkay & Taspinar 1995 (thesis section 2.5, Fig. 2.14).

    At each speed the amplitude (eq. 2.5) is minimised subject to F_rsf >= ``margin_n``
    (eq. 2.14, 50 N safety margin). Amplitude falls monotonically with c, so the optimum is
    the largest c in ``damping_range`` whose F_rsf still meets the margin (found by
    bisection on F_rsf, which falls with c above r = 1/sqrt(2)); the lower bound where even
    it cannot.
    """
    from dataclasses import replace

    low, high = damping_range
    out = np.empty(len(omega))
    for i, w in enumerate(np.atleast_1d(omega)):

        def f_rsf(c: float, w: float = w) -> float:
            return float(steady_state(w, replace(p, damping=c)).f_rsf_n) - margin_n

        if f_rsf(high) >= 0:
            out[i] = high
        elif f_rsf(low) < 0:
            out[i] = low
        else:
            a, b = low, high
            for _ in range(60):
                mid = 0.5 * (a + b)
                a, b = (mid, b) if f_rsf(mid) >= 0 else (a, mid)
            out[i] = a
    return out


# --- the friction damper (thesis eq. 2.1): describing function and Den Hartog's exact case --


def equivalent_damping(
    omega: np.ndarray | float, amplitude: np.ndarray | float, friction_n: float
) -> np.ndarray | float:
    """Describing-function viscous equivalent of a Coulomb level F_C, c_eq = 4 F_C / (pi omega X), N s/m.

    The first harmonic of F_C sign(x') under x = X sin(omega t) is (4 F_C / pi) in phase
    with the velocity, so c_eq dissipates the same energy per cycle, 4 F_C X (Den Hartog
    1931). ``omega`` rad/s, ``amplitude`` X in m (> 0), ``friction_n`` F_C in N.
    """
    return 4.0 * friction_n / (math.pi * np.asarray(omega) * np.asarray(amplitude))


@dataclass(frozen=True)
class FrictionSteady:
    """Steady 1x response of the friction SDOF at one speed (describing function).

    ``stuck``: the forcing m_u omega^2 does not exceed the friction's first harmonic
    4 F_C / pi, so no continuous-motion solution exists (the tub sticks, or moves in
    stick-slip that the describing function does not describe); X and F_T are then 0 and
    the unbalance force m_u omega^2 passes to the base through the locked suspension.
    """

    omega: float  # rad/s
    amplitude_m: float  # X, m
    equivalent_damping: float  # c_eq(omega, X) + c, N s/m (inf where stuck)
    vertical_force_n: float  # 1x amplitude of k x + c x' + F_C sign x', N
    stuck: bool


def free_stroke_harmonics(
    amplitude: np.ndarray | float, friction_n: float, free_stroke: float
) -> tuple[np.ndarray | float, np.ndarray | float]:
    """First harmonic of a Coulomb level F behind a lost motion of +/-s (a free-stroke
    friction damper) under x = X sin(omega t): (a, b) in N, a in phase with x, b with x'.

    From each reversal the element travels 2 s freely, then slides with F the rest of the
    half cycle, so F acts from sin(theta) = -1 + 2 s / X to the next reversal:
    b = (4 F / pi)(1 - s / X) (energy 4 F (X - s) per cycle, the describing function's
    4 F / pi at s = 0) and a = (4 F / pi) sqrt(sigma (1 - sigma)), sigma = s / X (a
    stiffness: the force starts late in the stroke). Both 0 for X <= s (it never slides).
    ``amplitude`` may be an array (then so are a and b)."""
    x = np.asarray(amplitude, dtype=float)
    slides = x > free_stroke
    sigma = np.where(slides, free_stroke / np.where(slides, x, 1.0), 1.0)  # sigma = 1: a = b = 0
    level = 4.0 * friction_n / math.pi
    a, b = level * np.sqrt(sigma * (1.0 - sigma)), level * (1.0 - sigma)
    return (float(a), float(b)) if x.ndim == 0 else (a, b)


def friction_steady(omega: float, p: SdofParams) -> FrictionSteady:
    """The describing-function steady state of M x'' + c x' + F_C sign x' + k x = m_u omega^2 sin omega t.

    X solves X = m_u omega^2 / |k - M omega^2 + i omega (c + c_eq(omega, X))| with
    c_eq = 4 F_C / (pi omega X): squared, (D^2 + omega^2 c^2) X^2 + 2 omega c f X + f^2 = F_0^2
    (D = k - M omega^2, f = 4 F_C / pi, F_0 = m_u omega^2), whose one positive root exists
    only while F_0 > f (otherwise: ``stuck``). Reduces to eq. 2.5 for F_C = 0. The
    transmitted 1x force is |k X + i (omega c X + f)| (eq. 2.9 with the friction's first
    harmonic in quadrature with the spring force).
    """
    f0 = p.unbalance * omega**2
    f = 4.0 * p.damper_friction / math.pi
    if p.damper_free_stroke > 0 and p.damper_friction > 0:
        x, c_eq, force = (float(v[0]) for v in _free_stroke_steady(np.array([omega]), p))
        return FrictionSteady(omega, x, c_eq, force, False)
    if f0 <= f:
        return FrictionSteady(omega, 0.0, math.inf, 0.0, True)
    d = p.stiffness - p.mass * omega**2
    wc = omega * p.damping
    a = d * d + wc * wc
    b = 2.0 * wc * f
    x = (-b + math.sqrt(b * b + 4.0 * a * (f0 * f0 - f * f))) / (2.0 * a)
    c_eq = p.damping + (float(equivalent_damping(omega, x, p.damper_friction)) if f > 0 else 0.0)
    force = math.hypot(p.stiffness * x, wc * x + f)
    return FrictionSteady(omega, x, c_eq, force, False)


def _free_stroke_steady(omega: np.ndarray, p: SdofParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`friction_steady` for a friction with a free stroke s (:func:`free_stroke_harmonics`)
    at every speed of ``omega`` (rad/s, an array) at once: (X m, c_eq N s/m, 1x force N) arrays.
    X is free (eq. 2.5) while that stays within s; otherwise the smallest X > s with
    |(D X + a(X)) + i (omega c X + b(X))| = m_u omega^2 (the first sign change on a fine log
    grid, then bisection to brentq's tolerance, 1e-12 s or 4 ulp). It always exists (below s
    the motion is free, and at large X the spring dominates), so the machine never sticks
    outright: the stops are reached each cycle. The transmitted 1x force is
    |k X + a + i (omega c X + b)|. Vectorised because the run summary evaluates it at every
    sample's speed (6800 speeds a 68 s case: 0.8 s as a loop of brentq calls)."""
    w = np.asarray(omega, dtype=float)
    f0 = p.unbalance * w**2
    d = p.stiffness - p.mass * w**2
    wc = w * p.damping
    s, fc = p.damper_free_stroke, p.damper_friction
    with np.errstate(divide="ignore"):
        free = np.where((d != 0) | (wc != 0), f0 / np.hypot(d, wc), math.inf)

    def residual(x: np.ndarray, rows: np.ndarray) -> np.ndarray:
        a, b = free_stroke_harmonics(x, fc, s)
        dd, ww, ff = (v[rows] if x.ndim == 1 else v[rows, None] for v in (d, wc, f0))
        return np.hypot(dd * x + a, ww * x + b) - ff

    x = np.where(free <= s, free, 0.0)
    rows = np.flatnonzero(free > s)
    if rows.size:
        high = np.maximum(2.0 * s, np.minimum(free[rows], 1e3 * s))
        while (low_end := residual(high, rows) <= 0).any():
            high = np.where(low_end, 2.0 * high, high)
        grid = s * np.geomspace(np.full(rows.size, 1.0 + 1e-9), high / s, 400, axis=1)
        first = np.argmax(residual(grid, rows) > 0, axis=1)
        picked = np.arange(rows.size)
        lo = np.where(first > 0, grid[picked, np.maximum(first - 1, 0)], s)  # residual(s) < 0
        hi = grid[picked, first]
        for _ in range(200):
            if (hi - lo <= 1e-12 * s + 4.0 * np.finfo(float).eps * hi).all():
                break
            mid = 0.5 * (lo + hi)
            above = residual(mid, rows) > 0
            hi, lo = np.where(above, mid, hi), np.where(above, lo, mid)
        x[rows] = 0.5 * (lo + hi)
    a, b, c_eq = np.zeros_like(x), np.zeros_like(x), np.full_like(x, p.damping)
    if rows.size:  # the sliding speeds; the free ones keep c (X may be 0 there, at rest)
        a[rows], b[rows] = free_stroke_harmonics(x[rows], fc, s)
        c_eq[rows] += b[rows] / (w[rows] * x[rows])
    return x, c_eq, np.hypot(p.stiffness * x + a, wc * x + b)


def den_hartog_amplitude(omega: float, p: SdofParams) -> tuple[float, bool]:
    """Exact steady amplitude of the forced Coulomb + viscous oscillator (Den Hartog 1931).

    M x'' + c x' + F_C sign x' + k x = F_0 sin(omega t + phi), F_0 = m_u omega^2, in the
    steady non-stop motion: x runs from -X (at rest) to +X in half a period with x' >= 0,
    solved in closed form from the linear ODE on that half period (matrix exponential E of
    the homogeneous part; the harmonic particular solution flips sign over it). With
    q = (x_h, x_h') the harmonic part's state at the start, the boundary conditions give
    q = -X e1 + (F_C / k) (E + I)^-1 (E - I) e1, and |(cos phi, sin phi)| = 1 a quadratic
    in X. Returns (X in m, nonstop): ``nonstop`` False where the motion of that solution
    stops within the half period or sticks at its turning point (Den Hartog's stop
    region; the value is then not the steady amplitude) or where no solution exists.
    """
    from scipy.linalg import expm

    f0 = p.unbalance * omega**2
    m, k, c, fc = p.mass, p.stiffness, p.damping, p.damper_friction
    h = f0 / complex(k - m * omega**2, c * omega)
    half = math.pi / omega
    a = np.array([[0.0, 1.0], [-k / m, -c / m]])
    e = expm(a * half)
    eye = np.eye(2)
    g = np.linalg.solve(e + eye, (e - eye) @ np.array([1.0, 0.0]))
    q = np.array([[h.imag, h.real], [omega * h.real, -omega * h.imag]])
    qi = np.linalg.inv(q)
    w = -qi @ np.array([1.0, 0.0])  # (cos phi, sin phi) = X w + u
    u = (fc / k) * (qi @ g)
    aa, bb, cc = w @ w, 2.0 * (u @ w), u @ u - 1.0
    disc = bb * bb - 4.0 * aa * cc
    if disc < 0:
        return 0.0, False
    roots = [r for r in ((-bb + math.sqrt(disc)) / (2 * aa), (-bb - math.sqrt(disc)) / (2 * aa)) if r > 0]
    if not roots:
        return 0.0, False
    x_amp = max(roots)
    cphi, sphi = x_amp * w + u
    # check the half period: x' >= 0 throughout, and a reversal (not a stick) at +X
    t = np.linspace(0.0, half, 401)
    ht = h * np.exp(1j * omega * t)
    hx = np.imag(ht) * cphi + np.real(ht) * sphi
    hv = np.imag(1j * omega * ht) * cphi + np.real(1j * omega * ht) * sphi
    y0 = np.array([-x_amp + fc / k - hx[0], -hv[0]])
    states = np.array([expm(a * ti) @ y0 for ti in t])
    v = states[:, 1] + hv
    forcing_end = f0 * (math.sin(omega * half) * sphi + math.cos(omega * half) * cphi)  # F_0 sin(pi + phi)
    nonstop = bool(v[1:-1].min() >= -1e-9 * omega * x_amp) and abs(forcing_end - k * x_amp) > fc
    return float(x_amp), nonstop
