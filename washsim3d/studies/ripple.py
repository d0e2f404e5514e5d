"""The 100 rpm speed ripple: the linearised drive, the thesis's 10.37 rpm, the supervisor's tables.

Linearised drive (thesis eqs. 3.14-3.23, 3.30): the drum (J, bearing damping B) under the
PI voltage loop of a DC motor (R, L, K_m, K_T), driven by the unbalance's gravity torque
T_L = m g r cos(w0 t) (eq. 3.12) at the rotation frequency w0. Small deviations w of the
speed obey (J s + B) w = K_T I - T_L with (L s + R) I = -(K_p + K_I / s) w - K_m w, so

    w / (-T_L) = H(s) = 1 / Z(s),   Z(s) = J s + B + K_T (K_p + K_m + K_I / s) / (L s + R)

and the steady ripple is a sinusoid of amplitude |H(j w0)| m g r: its deviation about the
reference (eq. 3.13) is |H(j w0)| m g r / sqrt(2). With L = 0, Re Z >= B + K_T K_m / R
(the back-EMF's damping) whatever the gains; with L > 0 the integral term lowers Re Z by
K_T K_I L / (R^2 + w0^2 L^2), so the largest ripple stable gains can give grows with L
(:meth:`Drive.largest_over_gains`). With no drive at all (the drum coasting with its
inertia) |Z| = |J j w0 + B|.

:func:`candidate_table` varies each parameter that sets the ripple; :func:`calibrate`
measures, on the 3D machine, the spin supervisor's calibration table
(washsim3d.control.supervision; its cap table comes from scenario runs, docs/topics/supervisor.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from washsim3d.control.supervision import DISTRIBUTION_RPM, MEASURE_S, SETTLE_S, SpinSupervisor
from washsim3d.inputs.programs import Program, Segment
from washsim3d.machine.drive import MotorParams, PIParams, laundry_inertia_per_kg
from washsim3d.machine.model import Constraints
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import override
from washsim3d.units import RPM

THESIS_800G_STD_RPM = 10.37
"""rpm: measured at 800 g on the thesis machine (section 3.2, Fig. 3.4; balanced load not stated)."""
THESIS_800G_KG = 0.8
THESIS_RADIUS_M = 0.198
"""m: the lead weights' radius (section 3.3.2, eq. 3.25)."""
DRUM_ONLY = Constraints(cabinet_fixed=True, tub_dofs=())
"""The 1-DOF drive: cabinet welded, tub joints removed; only the drum hinge moves."""


@dataclass(frozen=True)
class Drive:
    """The linearised drive's constants (SI): drum and load J, B; motor R, L, K_m, K_T; PI."""

    inertia: float  # kg m^2
    bearing: float  # N m s/rad
    motor: MotorParams
    pi: PIParams

    @classmethod
    def of(cls, params: MachineParams, motor: MotorParams | None = None, pi: PIParams | None = None) -> Drive:
        """J = J_dsm + j m_b + m_u r_u^2 (eq. 3.24), B = B0 + B1 m_b, of a parameter set."""
        d, load = params.drum, params.load
        return cls(
            inertia=d.axial_inertia
            + laundry_inertia_per_kg(params) * load.balanced_mass
            + load.unbalance_mass * load.unbalance_radius**2,
            bearing=d.bearing_damping + d.bearing_damping_per_kg * load.balanced_mass,
            motor=motor or MotorParams(),
            pi=pi or PIParams(),
        )

    def impedance(self, omega: float) -> complex:
        """Z(j omega) of the module docstring, N m s/rad."""
        s, m, pi = 1j * omega, self.motor, self.pi
        return (
            self.inertia * s
            + self.bearing
            + m.torque_constant * (pi.kp + m.back_emf + pi.ki / s) / (m.inductance * s + m.resistance)
        )

    def ripple_std_rpm(self, torque_nm: float, speed_rpm: float = 100.0) -> float:
        """Eq. 3.13's deviation of the linear steady ripple under a gravity torque of amplitude
        ``torque_nm`` (m g r) at ``speed_rpm``: |H(j w0)| m g r / sqrt(2), rpm."""
        return torque_nm / abs(self.impedance(speed_rpm * RPM)) / math.sqrt(2.0) / RPM

    def stable(self) -> bool:
        """The closed loop's characteristic polynomial J L s^3 + (J R + B L) s^2 +
        (B R + K_T (K_p + K_m)) s + K_T K_I has all roots in the left half-plane (Routh-Hurwitz)."""
        m, pi, j, b = self.motor, self.pi, self.inertia, self.bearing
        a3, a2 = j * m.inductance, j * m.resistance + b * m.inductance
        a1, a0 = b * m.resistance + m.torque_constant * (pi.kp + m.back_emf), m.torque_constant * pi.ki
        return min(a3, a2, a1) > 0 and a0 >= 0 and a2 * a1 > a3 * a0

    def largest_over_gains(
        self, torque_nm: float, *, kp: np.ndarray, ki: np.ndarray, speed_rpm: float = 100.0
    ) -> tuple[float, float, float]:
        """(std rpm, K_p, K_I): the largest deviation any stable gains of the grids give."""
        best = (0.0, math.nan, math.nan)
        for p in kp:
            for i in ki:
                drive = replace(self, pi=PIParams(kp=float(p), ki=float(i)))
                if drive.stable():
                    best = max(best, (drive.ripple_std_rpm(torque_nm, speed_rpm), float(p), float(i)))
        return best

    def open_loop_rpm(self, torque_nm: float, speed_rpm: float = 100.0) -> float:
        """The deviation with no drive at all (the drum's inertia and bearings alone), rpm."""
        w0 = speed_rpm * RPM
        return torque_nm / abs(complex(self.bearing, self.inertia * w0)) / math.sqrt(2.0) / RPM


def plateau_program(*, hold_s: float, plateau_rpm: float = 100.0) -> Program:
    """Ramp to the plateau in 3 s, hold ``hold_s``, then a slow ramp up (so the plateau is a
    distribution plateau: the spin supervisor's measurement runs on it)."""
    return Program(
        name="ripple_plateau",
        segments=(
            Segment(kind="ramp", to_rpm=plateau_rpm, duration_s=3.0),
            Segment(kind="hold", speed_rpm=plateau_rpm, duration_s=hold_s),
            Segment(kind="ramp", to_rpm=plateau_rpm + 100.0, duration_s=10.0),
        ),
    )


def measured_ripple(
    params: MachineParams,
    *,
    speed_rpm: float = 100.0,
    motor: MotorParams | None = None,
    pi: PIParams | None = None,
    constraints: Constraints | None = None,
    settle_s: float = SETTLE_S,
    measure_s: float = MEASURE_S,
) -> float:
    """The spin supervisor's reading (eq. 3.13, ``settle_s`` into the plateau, ``measure_s``
    of samples) of the speed ripple at ``speed_rpm`` on a 3D run of this machine
    (``constraints``: e.g. :data:`DRUM_ONLY`), rpm."""
    from washsim3d.sim.simulation import Simulation

    gains = SpinSupervisor(  # a measurement only: its tables are not used
        plateau_rpm=speed_rpm,
        distribution_rpm=speed_rpm,
        settle_s=settle_s,
        measure_s=measure_s,
        calibration_std_rpm=[0.0, 1.0],
        calibration_unbalance_kg_m=[0.0, 1.0],
    )
    program = plateau_program(hold_s=settle_s + measure_s + 0.5, plateau_rpm=speed_rpm)
    kwargs: dict[str, Any] = {} if constraints is None else {"constraints": constraints}
    sim = Simulation(params, program=program, motor=motor, pi=pi, controller=gains, sample_dt=0.01, **kwargs)
    sim.run(3.0 + settle_s + measure_s + 0.05)
    decision = sim.supervisor.decision() if sim.supervisor is not None else None
    if decision is None:
        raise RuntimeError("the supervisor made no decision on the plateau program")
    return float(decision["ripple_std_rpm"])


def thesis_case(params: MachineParams, *, balanced_kg: float = 0.0) -> MachineParams:
    """The thesis's 800 g at 198 mm on this machine, with a balanced load (Fig. 3.4 does not
    say which; 0 kg gives the largest ripple, Fig. 3.9)."""
    return override(
        params,
        {
            "load.balanced_mass": balanced_kg,
            "load.unbalance_mass": THESIS_800G_KG,
            "load.unbalance_radius": THESIS_RADIUS_M,
        },
    )


def candidate_table(params: MachineParams, *, simulate: bool = False) -> list[dict[str, Any]]:
    """Ripple deviation at 800 g (rpm) as each candidate parameter is varied alone from the
    machine's (0 kg balanced): the linear drive's value, and with ``simulate`` the 3D drum-only
    run's (seconds each; read 3 s into the plateau for 5 s). Rows: parameter, value, unit,
    linear_rpm, simulated_rpm."""
    base = thesis_case(params)
    motor0, pi0 = MotorParams(), PIParams()
    torque = THESIS_800G_KG * params.physics.gravity * THESIS_RADIUS_M
    rows: list[dict[str, Any]] = []

    def row(name: str, value: float, unit: str, p: MachineParams, motor: MotorParams, pi: PIParams) -> None:
        drive = Drive.of(p, motor, pi)
        out = {"parameter": name, "value": value, "unit": unit, "linear_rpm": drive.ripple_std_rpm(torque)}
        if simulate:
            out["simulated_rpm"] = measured_ripple(
                p, motor=motor, pi=pi, constraints=DRUM_ONLY, settle_s=3.0, measure_s=5.0
            )
        rows.append(out)

    row("nominal (thesis PI, SI reading)", 0.0, "", base, motor0, pi0)
    for kp in (0.0, 2.0, 10.0):
        row("pi.kp", kp, "V s/rad", base, motor0, replace(pi0, kp=kp))
    for ki in (0.0, 2.0, 100.0, 300.0):  # small K_I: the mean error, which eq. 3.13 counts, has not settled
        row("pi.ki", ki, "V/rad", base, motor0, replace(pi0, ki=ki))
    row(
        "PI gains read in rpm (x 60/2pi)",
        1 / RPM,
        "",
        base,
        motor0,
        PIParams(kp=pi0.kp / RPM, ki=pi0.ki / RPM),
    )
    for j in (0.05, 0.1):
        row("drum.axial_inertia", j, "kg m^2", override(base, {"drum.axial_inertia": j}), motor0, pi0)
    for mb in (3.0, 9.0):
        row("load.balanced_mass", mb, "kg", override(base, {"load.balanced_mass": mb}), motor0, pi0)
    for i_max in (1.0,):
        row("motor.current_limit", i_max, "A", base, replace(motor0, current_limit=i_max), pi0)
    for ell in (0.5, 2.0):
        row("motor.inductance", ell, "H", base, replace(motor0, inductance=ell), pi0)
    for ell in (0.05, 0.2):  # a loop resonant at the rotation frequency (K_I = J w0^2 R / K_T)
        motor = replace(motor0, inductance=ell)
        row(f"K_p = 0, K_I = 85 V/rad, L = {ell:g} H", ell, "H", base, motor, PIParams(kp=0.0, ki=85.0))
    for k in (1.0,):
        row(
            "motor.back_emf = torque_constant",
            k,
            "V s/rad",
            base,
            replace(motor0, back_emf=k, torque_constant=k),
            pi0,
        )
    return rows


def calibrate(
    params: MachineParams, unbalances_kg_m: tuple[float, ...], *, speed_rpm: float = DISTRIBUTION_RPM
) -> list[tuple[float, float]]:
    """(m_u kg m, ripple deviation rpm) of the spin supervisor's reading at ``speed_rpm`` on
    this machine, the unbalance at the parameter set's radius."""
    radius = params.load.unbalance_radius
    return [
        (mu, measured_ripple(override(params, {"load.unbalance_mass": mu / radius}), speed_rpm=speed_rpm))
        for mu in unbalances_kg_m
    ]
