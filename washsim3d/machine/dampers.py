"""Damper force laws, each pure (no MuJoCo) and testable alone.

- viscous (c v) and the thesis's dry-friction shock absorber (eq. 2.1, Coulomb + viscous)
  are native MuJoCo tendon elements (``damping``, ``frictionloss``), integrated implicitly
  with true stiction; :func:`coulomb_viscous_force` is their law for tests and the SDOF twin;
- the MR damper of Spencer, Dyke, Sain & Carlson 1997 (thesis eqs. 4.11-4.19) with its
  internal displacement y, Bouc-Wen variable z and voltage filter u, integrated by RK4
  sub-steps of the physics step (:class:`SpencerDamper`);
- the Bingham MR model (thesis eq. 4.3), a Coulomb level and a viscous coefficient that
  grow with the filtered voltage (:class:`BinghamParams`).

Sign convention: x is the damper's extension (m), v = dx/dt, F is the force the damper
exerts *against* extension (positive F resists extension, as F = c v for a dashpot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numba.extending
import numpy as np

from washsim3d.errors import InputError
from washsim3d.quantities import Checked, quantity

_SPENCER = "Spencer, Dyke, Sain & Carlson 1997 (J. Eng. Mech. 123(3)), thesis Table 4.2 in SI"

VOLTAGE_RANGE = (0.0, 2.25)
"""V: the range over which Spencer et al. identified the voltage dependence."""


def coulomb_viscous_force(v: float | np.ndarray, *, friction: float, damping: float) -> float | np.ndarray:
    """Thesis eq. 2.1: F_A = F_V + F_C = c v + F_c sgn(v) (resisting), N.

    At v = 0 the Coulomb part is anything in [-F_c, F_c] (stiction); this returns 0 there.
    """
    return damping * np.asarray(v) + friction * np.sign(v)


def bushed_friction_loop_energy(
    *,
    amplitude_m: float,
    freq_hz: float,
    friction: float,
    damping: float,
    bush_stiffness: float,
    bush_damping: float,
    steps_per_cycle: int = 200_000,
    cycles: int = 3,
) -> float:
    """Energy per cycle (J) of a dry-friction damper (eq. 2.1: F_c, c) in series with a
    Kelvin-Voigt bush (k_b, c_b) under the chain stroke x = X sin(omega t): the reference
    the ``rig damper`` loop with bushes is checked against (issue 22).

    The chain's one force F = k_b d + c_b d' (d: the bush's deflection) is the damper's:
    stuck, the damper's stroke s = x - d holds (d' = x') while |F| <= F_c; sliding with
    sign g, F = g F_c + c (x' - d'), so d' = (g F_c + c x' - k_b d) / (c_b + c), until
    s' = x' - d' changes sign. Integrated by explicit Euler on a fine grid (``steps_per_cycle``:
    the chain's time constant (c_b + c) / k_b is resolved by hundreds of steps); the last of
    ``cycles`` cycles is the steady loop, its area the integral of F x' dt. Without a bush
    (k_b -> inf) it is 4 F_c X + pi c omega X^2; a pure spring bush gives Den Hartog's
    elasto-plastic 4 F_c (X - F_c / k_b) for c = 0."""
    omega = 2.0 * math.pi * freq_hz
    dt = 1.0 / (freq_hz * steps_per_cycle)
    n = cycles * steps_per_cycle
    t = np.arange(n) * dt
    xdot = amplitude_m * omega * np.cos(omega * t)
    return float(_series_loop(xdot, dt, friction, damping, bush_stiffness, bush_damping, steps_per_cycle))


@numba.njit(cache=True)
def _series_loop(xdot, dt, friction, damping, k_b, c_b, last):  # noqa: ANN001, ANN202
    d = 0.0
    sliding = 0.0  # 0: stuck, else the sign of the damper's stroke rate
    energy = 0.0
    n = xdot.size
    for i in range(n):
        v = xdot[i]
        if sliding == 0.0:
            f = k_b * d + c_b * v
            if abs(f) > friction:
                sliding = 1.0 if f > 0 else -1.0
        if sliding != 0.0:
            if c_b + damping > 0.0:
                ddot = (sliding * friction + damping * v - k_b * d) / (c_b + damping)
            else:  # a spring bush on a pure Coulomb damper: held at F_c / k_b while it slides
                ddot = 0.0
                d = sliding * friction / k_b
            if (v - ddot) * sliding < 0.0:  # the damper's stroke rate reverses: it sticks
                sliding = 0.0
                ddot = v
        else:
            ddot = v
        f = k_b * d + c_b * ddot
        if i >= n - last:
            energy += f * v * dt
        d += ddot * dt
    return energy


@dataclass(frozen=True, kw_only=True)
class SpencerParams(Checked):
    """Spencer et al. 1997 phenomenological MR damper model, SI units."""

    c0a: float = quantity(2100.0, unit="N s/m", source=_SPENCER, ge=0)
    c0b: float = quantity(350.0, unit="N s/(m V)", source=_SPENCER, ge=0)
    k0: float = quantity(4690.0, unit="N/m", source=_SPENCER, ge=0)
    c1a: float = quantity(28300.0, unit="N s/m", source=_SPENCER, gt=0)
    c1b: float = quantity(295.0, unit="N s/(m V)", source=_SPENCER + " (thesis prints c_2b)", ge=0)
    k1: float = quantity(500.0, unit="N/m", source=_SPENCER, ge=0)
    x0: float = quantity(0.143, unit="m", source=_SPENCER)
    alpha_a: float = quantity(14000.0, unit="N/m", source=_SPENCER, ge=0)
    alpha_b: float = quantity(69500.0, unit="N/(m V)", source=_SPENCER, ge=0)
    gamma: float = quantity(3.63e6, unit="1/m^2", source=_SPENCER + " (363 cm^-2)", ge=0)
    beta: float = quantity(3.63e6, unit="1/m^2", source=_SPENCER + " (363 cm^-2)", ge=0)
    a: float = quantity(301.0, unit="1", source=_SPENCER)
    n: float = quantity(2.0, unit="1", source=_SPENCER, ge=1)
    eta: float = quantity(190.0, unit="1/s", source=_SPENCER, gt=0)

    def kernel_args(self) -> tuple[float, ...]:
        """The coefficients in the order the kernels take them."""
        return (
            self.c0a,
            self.c0b,
            self.k0,
            self.c1a,
            self.c1b,
            self.alpha_a,
            self.alpha_b,
            self.gamma,
            self.beta,
            self.a,
            self.n,
            self.eta,
        )

    def scaled(self, factor: float) -> SpencerParams:
        """Every force coefficient times ``factor``: the force scales exactly by it, while
        y, z and the loop shapes are unchanged (eqs. 4.11-4.15 are homogeneous in them)."""
        from dataclasses import replace

        keys = ("c0a", "c0b", "k0", "c1a", "c1b", "k1", "alpha_a", "alpha_b")
        return replace(self, **{k: getattr(self, k) * factor for k in keys})


def spencer_1997() -> SpencerParams:
    """The structural prototype damper (up to 3000 N), as identified by Spencer et al."""
    return SpencerParams()


WASHER_MR_SCALE = 0.15


def washer_mr() -> SpencerParams:
    """A washer-sized MR damper: Spencer 1997 with every force coefficient x 0.15, no accumulator.

    Washer dampers work at 50-200 N (Spelta et al. 2009: 100 N nominal; Tuerkay et al.
    1995: 44 N). Scaling by 0.15 gives +82/-82 N at 0 V and +243/-243 N at 2.25 V
    for the 2.5 Hz, 1.5 cm test (``washsim3d mr-loop --mr-model washer_mr``). k1 = 0: a
    through-rod damper has no gas accumulator, so it adds no static force to the tub.
    """
    from dataclasses import replace

    return replace(spencer_1997().scaled(WASHER_MR_SCALE), k1=0.0)


MR_PARAMETER_SETS = {"spencer_1997": spencer_1997, "washer_mr": washer_mr}


def mr_parameter_set(name: str) -> SpencerParams:
    if name not in MR_PARAMETER_SETS:
        raise InputError("--mr-model", name, "one of " + ", ".join(sorted(MR_PARAMETER_SETS)))
    return MR_PARAMETER_SETS[name]()


def check_voltage(volts: float, *, field: str = "volts") -> float:
    """The commanded voltage v must lie in VOLTAGE_RANGE."""
    low, high = VOLTAGE_RANGE
    if isinstance(volts, bool) or not isinstance(volts, (int, float)) or not (low <= volts <= high):
        raise InputError(field, volts, f"a voltage from {low:g} to {high:g} V")
    return float(volts)


def check_voltages(volts: np.ndarray, *, field: str = "volts") -> np.ndarray:
    """Every voltage of a table must lie in VOLTAGE_RANGE; the table as floats."""
    low, high = VOLTAGE_RANGE
    volts = np.asarray(volts, float)
    if np.any((volts < low) | (volts > high)):
        raise InputError(field, list(volts), f"voltages from {low:g} to {high:g} V")
    return volts


def spencer_derivatives(
    state: np.ndarray, x: float, v: float, volts: float, p: SpencerParams
) -> tuple[float, float, float]:
    """(dy/dt, dz/dt, du/dt) of eqs. 4.11-4.13 and 4.19 for state (y, z, u).

    dz/dt = -gamma |v - y'| z |z|^(n-1) - beta (v - y') |z|^n + A (v - y') (Spencer's form;
    the thesis's eq. 4.12 drops the factor z in the first term, errata).
    """
    y, z, u = state
    return _derivatives(y, z, u, x, v, volts, *p.kernel_args())


def spencer_force(state: np.ndarray, x: float, v: float, p: SpencerParams) -> float:
    """Damper force F = c1 y' + k1 (x - x0), N (eq. 4.15)."""
    y, z, u = state
    return _force(y, z, u, x, v, p.k1, p.x0, *p.kernel_args())


def spencer_step(
    state: np.ndarray, x: float, v: float, volts: float, dt: float, p: SpencerParams, substeps: int
) -> np.ndarray:
    """Advance (y, z, u) over dt by ``substeps`` RK4 steps, x moving at the constant rate v.

    Plain Python: the reference for the compiled twin :func:`spencer_step_fast`.
    """
    return np.array(_rk4(state[0], state[1], state[2], x, v, volts, dt, substeps, *p.kernel_args()))


@numba.extending.register_jitable
def _derivatives(y, z, u, x, v, volts, c0a, c0b, k0, c1a, c1b, alpha_a, alpha_b, gamma, beta, a, n, eta):  # noqa: ANN001, ANN202
    alpha = alpha_a + alpha_b * u
    c0 = c0a + c0b * u
    c1 = c1a + c1b * u
    ydot = (alpha * z + c0 * v + k0 * (x - y)) / (c0 + c1)
    rel = v - ydot
    az = abs(z)
    if n == 2.0:  # Spencer's exponent: products instead of pow() (the same values, 2x faster)
        az_n1, az_n = az, az * az
    else:
        az_n1, az_n = az ** (n - 1.0), az**n
    zdot = -gamma * abs(rel) * z * az_n1 - beta * rel * az_n + a * rel
    return ydot, zdot, -eta * (u - volts)


@numba.extending.register_jitable
def _force(y, z, u, x, v, k1, x0, c0a, c0b, k0, c1a, c1b, alpha_a, alpha_b, gamma, beta, a, n, eta):  # noqa: ANN001, ANN202
    alpha = alpha_a + alpha_b * u
    c0 = c0a + c0b * u
    c1 = c1a + c1b * u
    ydot = (alpha * z + c0 * v + k0 * (x - y)) / (c0 + c1)
    return c1 * ydot + k1 * (x - x0)


@numba.extending.register_jitable
def _rk4(
    y, z, u, x, v, volts, dt, substeps, c0a, c0b, k0, c1a, c1b, alpha_a, alpha_b, gamma, beta, a, n, eta
):  # noqa: ANN001, ANN202
    h = dt / substeps
    coeffs = (c0a, c0b, k0, c1a, c1b, alpha_a, alpha_b, gamma, beta, a, n, eta)
    for k in range(substeps):
        xk = x + v * k * h
        y1, z1, u1 = _derivatives(y, z, u, xk, v, volts, *coeffs)
        y2, z2, u2 = _derivatives(
            y + 0.5 * h * y1, z + 0.5 * h * z1, u + 0.5 * h * u1, xk + 0.5 * h * v, v, volts, *coeffs
        )
        y3, z3, u3 = _derivatives(
            y + 0.5 * h * y2, z + 0.5 * h * z2, u + 0.5 * h * u2, xk + 0.5 * h * v, v, volts, *coeffs
        )
        y4, z4, u4 = _derivatives(y + h * y3, z + h * z3, u + h * u3, xk + h * v, v, volts, *coeffs)
        y = y + h / 6.0 * (y1 + 2.0 * y2 + 2.0 * y3 + y4)
        z = z + h / 6.0 * (z1 + 2.0 * z2 + 2.0 * z3 + z4)
        u = u + h / 6.0 * (u1 + 2.0 * u2 + 2.0 * u3 + u4)
    return y, z, u


# The compiled twins: the very same source, compiled by numba (register_jitable lets the
# plain-Python functions run as they are and be inlined into compiled code); tests compare
# them to round-off.
_force_fast = numba.njit(cache=True)(_force)
_rk4_fast = numba.njit(cache=True)(_rk4)


def spencer_step_fast(
    state: np.ndarray, x: float, v: float, volts: float, dt: float, p: SpencerParams, substeps: int
) -> np.ndarray:
    """Compiled twin of :func:`spencer_step` (same arithmetic)."""
    return np.array(_rk4_fast(state[0], state[1], state[2], x, v, volts, dt, substeps, *p.kernel_args()))


def spencer_substeps(p: SpencerParams, dt: float, *, speed: float) -> int:
    """RK4 sub-steps for a stroke speed ``speed`` (m/s): the stiffest rate of the state,
    2 (gamma + beta) |v| z_sat (Bouc-Wen near saturation), eta (voltage filter) or
    A alpha(V_max) / (c0 + c1) (z feeding back through y' at rest), times the sub-step is
    kept at or below 1, where RK4 is stable and accurate (convergence:
    tests/machine/test_elements.py; the last rate, ~1610 1/s, found by tests/machine/test_properties.py:
    without it one sub-step of 2 ms or more blows up at rest).

    |z| saturates at (A / (gamma + beta))^(1/n) (0.644 cm for Spencer's values).
    """
    return _substeps(*substep_coefficients(p), dt, speed)


def substep_coefficients(p: SpencerParams) -> tuple[float, float, float]:
    """(n (gamma + beta), z_sat^(n-1), the speed-independent rate): what :func:`_substeps` takes."""
    z_sat = (p.a / max(p.gamma + p.beta, 1e-12)) ** (1.0 / p.n)
    coupling = p.a * (p.alpha_a + p.alpha_b * VOLTAGE_RANGE[1]) / (p.c0a + p.c1a)
    return p.n * (p.gamma + p.beta), z_sat ** (p.n - 1.0), max(p.eta, coupling)


@numba.extending.register_jitable
def _substeps(rate_per_speed, z_factor, rest_rate, dt, speed):  # noqa: ANN001, ANN202
    rate = max(rate_per_speed * abs(speed) * z_factor, rest_rate, 1e-9)
    return max(1, math.ceil(rate * dt))


@dataclass(frozen=True)
class Loop:
    """A force loop under x = X sin(2 pi f t): time (s), x (m), v (m/s), force (N)."""

    volts: float
    time: np.ndarray
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray

    def energy_per_cycle(self, freq_hz: float) -> float:
        """Dissipated energy over the last whole cycle, integral of F dx, J (> 0 dissipates)."""
        period = 1.0 / freq_hz
        last = self.time >= self.time[-1] - period
        return float(np.trapezoid(self.force[last] * self.v[last], self.time[last]))


def mr_loop(
    p: SpencerParams,
    *,
    volts: float,
    freq_hz: float = 2.5,
    amplitude_m: float = 0.015,
    cycles: int = 4,
    dt: float = 1e-4,
) -> Loop:
    """Steady force loop of the Spencer damper under x = X sin(2 pi f t) (thesis Fig. 4.7).

    Starts from rest at the filtered voltage u = v; the last cycle is the steady loop.
    """
    check_voltage(volts)
    omega = 2 * math.pi * freq_hz
    n = int(round(cycles / freq_hz / dt))
    substeps = spencer_substeps(p, dt, speed=amplitude_m * omega)
    state = np.array([0.0, 0.0, volts])
    time = np.arange(n + 1) * dt
    x = amplitude_m * np.sin(omega * time)
    v = amplitude_m * omega * np.cos(omega * time)
    force = np.empty(n + 1)
    for k in range(n + 1):
        force[k] = spencer_force(state, x[k], v[k], p)
        if k < n:
            # x between samples moves at the mean rate of the interval
            rate = (x[k + 1] - x[k]) / dt
            state = spencer_step_fast(state, x[k], rate, volts, dt, p, substeps)
    return Loop(volts=volts, time=time, x=x, v=v, force=force)


@dataclass(frozen=True, kw_only=True)
class BinghamParams(Checked):
    """Bingham MR model, thesis eq. 4.3: F = f_c(u) sgn(v) + c0(u) v + f0.

    Defaults: the washer-sized Spencer damper's large-velocity behaviour fitted as a
    yield force and a post-yield slope (c0 from Spencer's c0 x 0.15, f_c from alpha z_sat x 0.15).
    """

    fc_a: float = quantity(13.5, unit="N", source="washer_mr alpha_a z_sat", ge=0)
    fc_b: float = quantity(67.1, unit="N/V", source="washer_mr alpha_b z_sat", ge=0)
    c0_a: float = quantity(315.0, unit="N s/m", source="washer_mr c0a", ge=0)
    c0_b: float = quantity(52.5, unit="N s/(m V)", source="washer_mr c0b", ge=0)
    f0: float = quantity(0.0, unit="N", source="offset; 0: no accumulator")
    eta: float = quantity(190.0, unit="1/s", source=_SPENCER + " (same voltage filter)", gt=0)

    def coulomb(self, u: float) -> float:
        return self.fc_a + self.fc_b * u

    def viscous(self, u: float) -> float:
        return self.c0_a + self.c0_b * u


def bingham_force(v: float | np.ndarray, u: float, p: BinghamParams) -> float | np.ndarray:
    """Thesis eq. 4.3 for non-zero velocity (at v = 0 the Coulomb part is stiction)."""
    return p.coulomb(u) * np.sign(v) + p.viscous(u) * np.asarray(v) + p.f0
