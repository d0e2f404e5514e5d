"""Time-domain simulation of the 3D washer with its callback elements.

Elements with state or laws MuJoCo lacks (the MR dampers, the motor electrics and its PI
speed control) run in MuJoCo's control callback (``mujoco.set_mjcb_control``), installed
after compiling and removed after the run (callbacks are process-global: one simulation
per process at a time). Their forces enter through actuators (damper tendons, drum hinge).
Linear springs, viscous damping and dry friction stay native in the model.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco
import numpy as np

from washsim3d import names
from washsim3d.controllers import Controller, Measurements
from washsim3d.drive import Drive, MotorParams, PIParams
from washsim3d.elements import (
    BinghamParams,
    _force_fast,
    _rk4_fast,
    check_voltage,
    mr_parameter_set,
    spencer_substeps,
)
from washsim3d.errors import InputError
from washsim3d.model import FULL, Constraints, build_model
from washsim3d.params import MachineParams
from washsim3d.physics import Washer
from washsim3d.programs import Program
from washsim3d.sdof import RPM
from washsim3d.simulate import check_health

SIGNAL_UNITS = {
    "time": "s",
    "reference_rpm": "rpm",
    "drum_speed_rpm": "rpm",
    "drum_angle_rad": "rad",
    "motor_current_a": "A",
    "motor_voltage_v": "V",
    "motor_torque_nm": "N m",
    "tub_displacement_m": "m",
    "tub_rotation_rad": "rad",
    "tub_acceleration_m_s2": "m/s^2",
    "cabinet_position_m": "m",
    "cabinet_yaw_rad": "rad",
    "damper_stroke_m": "m",
    "damper_velocity_m_s": "m/s",
    "damper_force_n": "N",
    "mr_filtered_volts": "V",
    "command_volts": "V",
    "active_force_n": "N",
    "foot_force_n": "N",
    "suspension_force_n": "N",
    "body_pos_m": "m",
    "body_quat_wxyz": "1",
}
"""Every recorded signal and its unit; multi-axis signals have trailing axes (x, y, z),
dampers (names.DAMPERS) or feet (names.FEET). ``suspension_force_n`` is the force of the
springs, dampers and bellows on the cabinet (world frame; -M g at rest); ``body_pos_m``
and ``body_quat_wxyz`` are the world poses of names.POSE_BODIES."""


@dataclass
class Trajectory:
    """Named, decimated signals (numpy arrays, first axis time) with their units."""

    signals: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=lambda: dict(SIGNAL_UNITS))

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def save(self, path: str | Path) -> None:
        np.savez_compressed(
            path, **self.signals, **{f"unit__{k}": np.array(v) for k, v in self.units.items()}
        )

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        with np.load(path) as data:
            signals = {k: data[k] for k in data.files if not k.startswith("unit__")}
            units = {k.removeprefix("unit__"): str(data[k]) for k in data.files if k.startswith("unit__")}
        return cls(signals=signals, units=units)


@dataclass
class _MRDamper:
    """One Spencer damper on a tendon: its state (y, z, u) and the force it applies."""

    tendon: int
    actuator: int
    home_length: float
    static_force: float
    args: tuple[float, ...]
    k1: float
    x0: float
    state: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force: float = 0.0


class Simulation:
    """The washer in time: a drive (program + PI motor, or an ideal speed hold) and dampers.

    ``program`` runs the motor model under PI control; without it the drum is held at
    ``hold_rpm`` by the ideal speed servo. ``volts`` is the constant MR command (0-2.25 V);
    a ``controller`` (washsim3d.controllers) instead sets the voltage and an active vertical
    force on the tub (applied along the damper tendons) every ``controller.ctrl_dt``.
    """

    def __init__(
        self,
        params: MachineParams,
        *,
        constraints: Constraints = FULL,
        program: Program | None = None,
        hold_rpm: float | None = None,
        volts: float = 0.0,
        motor: MotorParams | None = None,
        pi: PIParams | None = None,
        bingham: BinghamParams | None = None,
        controller: Controller | None = None,
        sample_dt: float = 0.01,
    ) -> None:
        if (program is None) == (hold_rpm is None):
            raise InputError("program", program, "either a program or a hold speed, not both or neither")
        kind = params.suspension.damper_kind
        if kind in ("mr", "bingham") or program is not None or controller is not None:
            if params.physics.integrator == "RK4":
                raise InputError(
                    "physics.integrator",
                    "RK4",
                    "implicitfast, implicit or Euler with callback elements (RK4 calls them 4 times a step)",
                )
        if program is not None:
            params = replace(params, drum=replace(params.drum, servo_gain=0.0))
        self.params = params
        self.program = program
        self.hold_rpm = hold_rpm
        self.volts = check_voltage(volts, field="volts")
        self.model = build_model(params, constraints=constraints)
        self.washer = Washer(self.model)
        self.washer.reset_home()
        self.drive = Drive(motor or MotorParams(), pi or PIParams()) if program is not None else None
        self.bingham = bingham or BinghamParams()
        self.controller = controller
        self._ctrl_every = 1
        if controller is not None:
            controller.reset()
            if controller.ctrl_dt is not None:
                ratio = controller.ctrl_dt / self.model.opt.timestep
                if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
                    raise InputError(
                        f"{controller.name}.ctrl_dt",
                        controller.ctrl_dt,
                        f"an integer multiple of physics.timestep = {self.model.opt.timestep:g} s",
                    )
                self._ctrl_every = int(round(ratio))
        self._steps = 0
        self.active_force = 0.0
        self._lean = math.cos(params.suspension.damper_angle)
        self._accel_adr = self.model.sensor(names.TUB_ACCEL).adr[0]
        self._last_damper_force = np.zeros(2)
        self._active_per_damper = 0.0
        self.sample_every = max(1, int(round(sample_dt / self.model.opt.timestep)))
        self._damper_tendons = [self.model.tendon(t).id for t in names.DAMPERS]
        self._damper_actuators = [self.model.actuator(a).id for a in names.DAMPER_FORCES]
        self._home_lengths = self.washer.tendon_lengths(names.DAMPERS)
        self._bingham_u = [0.0, 0.0]
        self._mr: list[_MRDamper] = []
        if kind == "mr":
            p = mr_parameter_set(params.suspension.damper_mr_set)
            for tendon, actuator, home in zip(
                self._damper_tendons, self._damper_actuators, self._home_lengths, strict=True
            ):
                # The accumulator's static force k1 (0 - x0) is carried by the springs: the
                # applied force is taken relative to it, so home stays the equilibrium.
                self._mr.append(
                    _MRDamper(
                        tendon=tendon,
                        actuator=actuator,
                        home_length=float(home),
                        static_force=-p.k1 * p.x0,
                        args=p.kernel_args(),
                        k1=p.k1,
                        x0=p.x0,
                    )
                )
            self._mr_params = p
        if hold_rpm is not None:
            omega = hold_rpm * RPM
            self.washer.set_drum_speed(omega)
            self.washer.hold_drum_speed(omega)

    # --- the control callback -------------------------------------------------------------
    def measurements(self) -> Measurements:
        """What a real machine's sensors give now (vertical components; see controllers)."""
        w, d = self.washer, self.washer.data
        gravity = -self.model.opt.gravity[2]
        return Measurements(
            time=d.time,
            drum_speed=w.drum_speed(),
            tub_acceleration=float(d.sensordata[self._accel_adr + 2] - gravity),
            tub_displacement=float(w.tub_displacement()[2]),
            tub_velocity=float(w.tub_velocity()[2]),
            cabinet_velocity=w.cabinet_vertical_velocity(),
            vertical_damper_force=float(self._last_damper_force.sum() * self._lean),
        )

    def _control(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        dt = m.opt.timestep
        if self.controller is not None and self._steps % self._ctrl_every == 0:
            command = self.controller(self.measurements())  # held until the next control step
            self.volts = min(max(command.volts, 0.0), 2.25)
            self.active_force = command.force
            self._active_per_damper = command.force / (
                2.0 * self._lean
            )  # pushes the tub up along both dampers
        self._steps += 1
        active_per_damper = self._active_per_damper
        if self.drive is not None:
            torque = self.drive.step(self.washer.drum_speed(), self.program.reference(d.time), dt)
            d.ctrl[self.washer.motor] = torque
        kind = self.params.suspension.damper_kind
        if kind == "mr":
            for damper in self._mr:
                x = d.ten_length[damper.tendon] - damper.home_length
                v = d.ten_velocity[damper.tendon]
                y, z, u = damper.state
                damper.force = (
                    _force_fast(y, z, u, x, v, damper.k1, damper.x0, *damper.args) - damper.static_force
                )
                d.ctrl[damper.actuator] = -damper.force  # resists extension
                substeps = spencer_substeps(self._mr_params, dt, speed=v)
                damper.state = _rk4_fast(y, z, u, x, v, self.volts, dt, substeps, *damper.args)
        elif kind == "bingham":
            b = self.bingham
            decay = math.exp(-b.eta * dt)
            for i, tendon in enumerate(self._damper_tendons):
                u = self._bingham_u[i]
                m.tendon_frictionloss[tendon] = b.coulomb(u)
                m.tendon_damping[tendon] = b.viscous(u)
                d.ctrl[self._damper_actuators[i]] = -b.f0 + active_per_damper
                self._bingham_u[i] = self.volts + (u - self.volts) * decay
        else:
            for actuator in self._damper_actuators:
                d.ctrl[actuator] = active_per_damper
        if self.controller is not None:
            self._last_damper_force = self._passive_damper_forces()

    @contextlib.contextmanager
    def _callbacks(self) -> Iterator[None]:
        mujoco.set_mjcb_control(self._control)
        try:
            yield
        finally:
            mujoco.set_mjcb_control(None)

    # --- measurements ---------------------------------------------------------------------
    def _passive_damper_forces(self) -> np.ndarray:
        """The dampers' own resistance (viscous + MR), without the active force: the load cells."""
        d = self.washer.data
        viscous = np.array([self.model.tendon_damping[t] * d.ten_velocity[t] for t in self._damper_tendons])
        if self._mr:
            viscous += np.array([dm.force for dm in self._mr])
        return viscous

    def damper_forces(self) -> np.ndarray:
        """Force of each damper resisting its extension (viscous + dry friction + callback), N."""
        m, d = self.model, self.washer.data
        out = np.zeros(len(self._damper_tendons))
        for i, (tendon, act) in enumerate(zip(self._damper_tendons, self._damper_actuators, strict=True)):
            out[i] = m.tendon_damping[tendon] * d.ten_velocity[tendon] - (
                d.actuator_force[act] - self._active_per_damper
            )
        friction_rows = np.nonzero(d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_FRICTION_TENDON)[0]
        for row in friction_rows:
            tendon = d.efc_id[row]
            if tendon in self._damper_tendons:
                out[self._damper_tendons.index(tendon)] -= d.efc_force[row]
        return out

    def filtered_volts(self) -> np.ndarray:
        if self._mr:
            return np.array([dm.state[2] for dm in self._mr])
        if self.params.suspension.damper_kind == "bingham":
            return np.array(self._bingham_u)
        return np.zeros(len(self._damper_tendons))

    def _sample(self, out: dict[str, list], reference: float | None) -> None:
        w, d = self.washer, self.washer.data
        out["time"].append(d.time)
        out["reference_rpm"].append(np.nan if reference is None else reference)
        out["drum_speed_rpm"].append(w.drum_speed() / RPM)
        out["drum_angle_rad"].append(w.drum_angle())
        drive = self.drive
        out["motor_current_a"].append(drive.current if drive else 0.0)
        out["motor_voltage_v"].append(drive.voltage if drive else 0.0)
        out["motor_torque_nm"].append(
            d.actuator_force[w.motor] + (d.actuator_force[w.servo] if w.servo >= 0 else 0)
        )
        out["tub_displacement_m"].append(w.tub_displacement())
        out["tub_rotation_rad"].append(w.tub_rotation())
        out["tub_acceleration_m_s2"].append(
            d.sensordata[self.model.sensor(names.TUB_ACCEL).adr[0] :][:3].copy()
        )
        out["cabinet_position_m"].append(w.cabinet_position())
        out["cabinet_yaw_rad"].append(w.cabinet_yaw())
        out["damper_stroke_m"].append(w.damper_strokes() - self._home_lengths)
        out["damper_velocity_m_s"].append(w.damper_velocities())
        out["damper_force_n"].append(self.damper_forces())
        out["mr_filtered_volts"].append(self.filtered_volts())
        out["command_volts"].append(self.volts)
        out["active_force_n"].append(self.active_force)
        out["foot_force_n"].append(w.foot_forces())
        out["suspension_force_n"].append(w.suspension_force_on_cabinet())
        pos, quat = w.body_poses()
        out["body_pos_m"].append(pos)
        out["body_quat_wxyz"].append(quat)

    def run(
        self, duration_s: float | None = None, *, progress: Callable[[float], None] | None = None
    ) -> Trajectory:
        """Step to ``duration_s`` (default: the program's length), sampling every sample_dt.

        ``progress(t)`` is called about once a simulated second.

        Raises :class:`~washsim3d.errors.SimulationDiverged` on non-finite state or a
        MuJoCo warning.
        """
        if duration_s is None:
            if self.program is None:
                raise InputError("duration_s", None, "a duration when the drum is held at a speed")
            duration_s = self.program.duration_s
        if not duration_s > 0:
            raise InputError("duration_s", duration_s, "a duration > 0 s")
        m, d = self.model, self.washer.data
        steps = int(round(duration_s / m.opt.timestep))
        report_every = max(1, int(round(1.0 / m.opt.timestep)))
        out: dict[str, list] = {k: [] for k in SIGNAL_UNITS}
        mujoco.mj_forward(m, d)  # before installing: a callback call advances element states
        self._sample(out, self._reference(d.time))
        last_good = d.time
        with self._callbacks():
            for step in range(1, steps + 1):
                mujoco.mj_step(m, d)
                if step % self.sample_every == 0:
                    check_health(m, d, last_good=last_good)
                    self._sample(out, self._reference(d.time))
                    last_good = d.time
                if progress is not None and step % report_every == 0:
                    progress(d.time)
        check_health(m, d, last_good=last_good)
        return Trajectory(signals={k: np.asarray(v) for k, v in out.items()})

    def _reference(self, time: float) -> float | None:
        return self.program.reference(time) if self.program is not None else self.hold_rpm
