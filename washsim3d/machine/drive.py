"""The drum drive of thesis section 3.3: a direct-drive DC motor under PI speed control.

Armature (eqs. 3.14-3.18): L di/dt = V - R i - K_m w; torque T = K_T i (eq. 3.19) on the
drum hinge; the drum's J and bearing/air damping B (eqs. 3.21-3.24) are in the MJCF (body
inertia, joint damping). PI control (eq. 3.30) with the saturation of eq. 3.31.

Unit interpretation (thesis errata, eqs. 3.30-3.32): the thesis multiplies K_m = 4 by
w = 100 rpm to get 484 V. Read in SI, as eq. 3.15 requires, K_m = 4 V s/rad and
K_T = 4 N m/A (equal in SI), and V_max(100 rpm) = 7 x 12 + 4 x 10.47 = 125.9 V. The PI
gains K_p = 5 V s/rad and K_I = 25 V/rad act on the speed error in rad/s (eq. 3.30 writes
e = 100 - w with w in rpm). Measured on the 3D machine at 800 g: with the error in rpm
the loop is 9.5 x stiffer and the speed-ripple deviation *rises* with balanced load
(0.71 rpm at 0 kg, 0.91 rpm at 9 kg), against Fig. 3.9; read in rad/s it falls, as
Fig. 3.9 shows (docs/thesis_errata.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba.extending
import numpy as np

from washsim3d.machine.params import MachineParams
from washsim3d.quantities import Checked, quantity
from washsim3d.units import RPM

_THESIS = "thesis (ITU 2002)"
MAX_SPEED_RPM = 1600.0
"""rpm: the fastest spin the drive and the model are meant for (production machines: 1600)."""


@dataclass(frozen=True, kw_only=True)
class MotorParams(Checked):
    """Brushless direct-drive motor (thesis section 3.3.1, eq. 3.32)."""

    resistance: float = quantity(12.0, unit="ohm", source=_THESIS + " eq. 3.32", gt=0)
    inductance: float = quantity(
        0.05, unit="H", source="washsim3d choice: not given in the thesis; L/R = 4 ms", gt=0
    )
    back_emf: float = quantity(4.0, unit="V s/rad", source=_THESIS + " eq. 3.32 (K_m = 4, SI reading)", gt=0)
    torque_constant: float = quantity(4.0, unit="N m/A", source="= K_m in SI (eq. 3.19)", gt=0)
    current_limit: float = quantity(7.0, unit="A", source=_THESIS + " section 3.3.3", gt=0)


@dataclass(frozen=True, kw_only=True)
class PIParams(Checked):
    """PI speed controller of eq. 3.30 (error in rad/s, output in volts)."""

    kp: float = quantity(5.0, unit="V s/rad", source=_THESIS + " section 3.3.3 (SI reading)", ge=0)
    ki: float = quantity(25.0, unit="V/rad", source=_THESIS + " section 3.3.3 (SI reading)", ge=0)


def voltage_limit(motor: MotorParams, speed: float) -> float:
    """V_max = i_max R + K_m |w| (eq. 3.31), evaluated at the present speed w (rad/s)."""
    return motor.current_limit * motor.resistance + motor.back_emf * abs(speed)


def kernel_args(motor: MotorParams, pi: PIParams) -> tuple[float, ...]:
    """The drive's constants in the order :func:`drive_step` takes them."""
    return (
        motor.resistance,
        motor.inductance,
        motor.back_emf,
        motor.torque_constant,
        motor.current_limit,
        pi.kp,
        pi.ki,
    )


@numba.extending.register_jitable
def drive_step(current, integral, speed, reference_rpm, dt, r, ell, k_m, k_t, i_max, kp, ki):  # noqa: ANN001, ANN201
    """One physics step of the PI-controlled motor: (current, integral, voltage, torque).

    ``reference_rpm`` NaN: coast (the driver opens the circuit). Plain Python for
    the element step (washsim3d.sim.element_step), interpreted or compiled.
    """
    if math.isnan(reference_rpm):
        return 0.0, 0.0, 0.0, 0.0
    error = reference_rpm * RPM - speed
    limit = i_max * r + k_m * abs(speed)  # eq. 3.31, as voltage_limit()
    command = kp * error + ki * integral
    voltage = min(max(command, -limit), limit)
    if voltage == command or (command > limit) != (error > 0):
        integral += error * dt  # conditional integration: no wind-up in saturation
    # exact solution of L di/dt = V - R i - K_m w over the step (V, w held)
    steady = (voltage - k_m * speed) / r
    decay = math.exp(-r * dt / ell)
    current = steady + (current - steady) * decay
    current = min(max(current, -i_max), i_max)
    return current, integral, voltage, k_t * current


THESIS_COAST_DOWN = {0.0: 3.2, 3.0: 5.3, 6.0: 7.6, 9.0: 10.5}
"""Coast-down time constants tau (s) per balanced load (kg), thesis section 3.3.2."""


def fit_coast_down(
    taus: dict[float, float], *, laundry_inertia_per_kg: float, unbalance_inertia: float = 0.0
) -> tuple[float, float, float]:
    """(J_dsm, B0, B1): drum inertia and bearing damping B = B0 + B1 m_b fitted to tau(m_b).

    tau = J / B (eq. 3.27) with J = J_dsm + j m_b + J_u (eq. 3.24) gives the linear system
    tau (B0 + B1 m_b) - J_dsm = j m_b + J_u... solved by least squares. A constant B cannot
    fit the thesis's four values within 5 % (they are not linear in load): B1 takes it up.
    """
    masses = np.array(sorted(taus))
    tau = np.array([taus[m] for m in masses])
    a = np.column_stack([tau, tau * masses, -np.ones_like(masses)])
    b = laundry_inertia_per_kg * masses + unbalance_inertia
    (b0, b1, j_dsm), *_ = np.linalg.lstsq(a, b, rcond=None)
    return float(j_dsm), float(b0), float(b1)


@dataclass(frozen=True)
class DriveReach:
    """What the drum drive (thesis section 3.3) can do on this machine.

    The motor's torque is at most T = K_T i_max (4 N m/A x 7 A = 28 N m; the voltage limit
    of eq. 3.31 is i_max R + K_m w, so the current limit, not the voltage, binds). Against it:
    the bearing damping B = B0 + B1 m_b (coast-down fit, washsim3d.machine.params.DrumParams), the
    drum's inertia J = J_dsm + j m_b + m_u r_u^2 (eq. 3.24) when it speeds up, and the
    unbalance's gravity torque m_u g r_u, which the motor must lift over the top from rest.
    Steady speed: B w <= T (the gravity torque averages out over a turn); a ramp:
    J dw/dt + B w <= T at its end.
    """

    torque_max: float  # N m
    bearing: float  # N m s/rad
    inertia: float  # kg m^2
    lift_torque: float  # N m

    @classmethod
    def of(cls, params: MachineParams, motor: MotorParams | None = None) -> DriveReach:
        motor = motor or MotorParams()
        d, load = params.drum, params.load
        bearing = d.bearing_damping + d.bearing_damping_per_kg * load.bearing_mass
        if load.laundry:  # the worst the lumps can do: the whole wet load on one side of the wall
            radius = d.radius - load.lump_radius
            return cls(
                torque_max=motor.torque_constant * motor.current_limit,
                bearing=bearing,
                inertia=d.axial_inertia + load.wet_mass * radius**2,
                lift_torque=load.wet_mass * params.physics.gravity * radius,
            )
        return cls(
            torque_max=motor.torque_constant * motor.current_limit,
            bearing=bearing,
            inertia=d.axial_inertia
            + laundry_inertia_per_kg(params) * load.balanced_mass
            + load.unbalance_mass * load.unbalance_radius**2,
            lift_torque=load.unbalance_mass * params.physics.gravity * load.unbalance_radius,
        )

    @property
    def steady_rpm(self) -> float:
        """The fastest speed the motor holds against the bearing damping, rpm."""
        return self.torque_max / self.bearing / RPM if self.bearing > 0 else math.inf

    def ramp_limit_rpm(self, from_rpm: float, to_rpm: float, duration_s: float) -> float:
        """The farthest ``to_rpm`` a ramp from ``from_rpm`` in ``duration_s`` can follow
        (upwards: J a + B w <= T; downwards: J a - B w <= T, braking)."""
        w0, j = from_rpm * RPM, self.inertia / duration_s
        if to_rpm >= from_rpm:
            return (self.torque_max + j * w0) / (j + self.bearing) / RPM
        return max(0.0, (j * w0 - self.torque_max) / (j + self.bearing) / RPM)

    def text(self) -> str:
        return (
            f"K_T i_max = {self.torque_max:g} N m against B = {self.bearing:.4g} N m s/rad, "
            f"J = {self.inertia:.3g} kg m^2"
        )


def laundry_inertia_per_kg(params: MachineParams) -> float:
    """Axial inertia per kg of the balanced laundry: the thin cylindrical shell with end caps of
    washsim3d.machine.model (radius load.laundry_radius, length 2 MachineParams.laundry_half_length),
    kg m^2/kg."""
    r, length = params.load.laundry_radius, 2 * params.laundry_half_length
    side, caps = 2 * math.pi * r * length, 2 * math.pi * r**2
    return (side * r**2 + caps * r**2 / 2) / (side + caps)
