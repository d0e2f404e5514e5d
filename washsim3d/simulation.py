"""Time-domain simulation of the 3D washer with its callback elements.

Elements with state or laws MuJoCo lacks (the MR dampers, the motor electrics and its PI
speed control) and the controller run in MuJoCo's control callback
(``mujoco.set_mjcb_control``), installed after compiling and removed after the run
(callbacks are process-global: one simulation per process at a time). Their forces
enter through actuators (damper tendons, drum hinge). Linear springs, viscous damping
and dry friction stay native in the model.

Two callbacks run the same laws: the Python one here (the reference, and the only one
for a controller without a compiled law, e.g. repetitive control) and the native one of
:mod:`washsim3d.callbacks` (default), which lets MuJoCo step from sample to sample
without Python. Samples copy raw MjData arrays (:class:`~washsim3d.physics.Frames`);
the named signals are derived after the run.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from washsim3d import callbacks, names
from washsim3d.controllers import V_MAX, Controller, Measurements, compiled_law
from washsim3d.drive import Drive, MotorParams, PIParams, kernel_args
from washsim3d.elements import (
    BinghamParams,
    _force,
    _rk4,
    check_voltage,
    mr_parameter_set,
    spencer_substeps,
    substep_coefficients,
)
from washsim3d.errors import InputError, SimulationInterrupted
from washsim3d.health import Watchdog
from washsim3d.model import FULL, Constraints, build_model
from washsim3d.params import MachineParams
from washsim3d.physics import Frames, Washer
from washsim3d.programs import Program
from washsim3d.sdof import RPM
from washsim3d.trajectory import SIGNAL_UNITS, Trajectory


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
    ``compiled``: run the native callback (None: whenever the controller has a compiled
    law) or the Python reference callback (False).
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
        compiled: bool | None = None,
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
        law = compiled_law(controller) if controller is not None else None
        if compiled and controller is not None and law is None:
            raise InputError(
                "compiled", True, f"False for the {controller.name} controller (its law runs only in Python)"
            )
        self.compiled = (controller is None or law is not None) if compiled is None else compiled
        self._native = self._native_callback(law) if self.compiled else None
        self._native_index = self._native_outputs()

    def _native_callback(self, law: tuple[int, np.ndarray] | None) -> callbacks.CompiledCallback:
        """The compiled callback's constants and indices (its states are loaded per run)."""
        m, w = self.model, self.washer
        cb = callbacks.CompiledCallback(m, w.data)
        kind = self.params.suspension.damper_kind
        cb.set_slots(
            motor=w.motor,
            drum_v=w._drum_v,
            slide_zq=w._slide_q[2],
            slide_zv=w._slide_v[2],
            cabinet_vz=w._cab_v + 2 if w._cab_v >= 0 else -1,
            accel_z=self._accel_adr + 2,
            tendon0=self._damper_tendons[0],
            tendon1=self._damper_tendons[1],
            actuator0=self._damper_actuators[0],
            actuator1=self._damper_actuators[1],
            damper_kind={"mr": callbacks.KIND_MR, "bingham": callbacks.KIND_BINGHAM}.get(
                kind, callbacks.KIND_NATIVE
            ),
        )
        cb.set(lean=self._lean, gravity=-m.opt.gravity[2])
        if self.drive is not None:
            names_ = ("r", "ell", "k_m", "k_t", "i_max", "kp", "ki")
            cb.set(**dict(zip(names_, kernel_args(self.drive.motor, self.drive.pi), strict=True)))
            cb.set_program(self.program.table)
        if self._mr:
            p = self._mr_params
            coefficients = ("c0a", "c0b", "k0", "c1a", "c1b", "alpha_a", "alpha_b", "gamma", "beta")
            cb.set(**dict(zip((*coefficients, "a", "n", "eta"), p.kernel_args(), strict=True)))
            cb.set(static=self._mr[0].static_force, k1=p.k1, x0=p.x0)
            cb.set(**dict(zip(("sub_rate", "sub_z", "sub_rest"), substep_coefficients(p), strict=True)))
            cb.set(home0=self._mr[0].home_length, home1=self._mr[1].home_length)
        b = self.bingham
        cb.set(fc_a=b.fc_a, fc_b=b.fc_b, c0_a=b.c0_a, c0_b=b.c0_b, f0=b.f0, b_eta=b.eta)
        if law is not None:
            cb.set_law(*law, every=self._ctrl_every)
        return cb

    def _load_native(self) -> None:
        """The element states as the Python objects hold them, into the native callback."""
        cb = self._native
        cb.set(volts=self.volts, active_force=self.active_force, active_per_damper=self._active_per_damper)
        cb.set(last_force0=self._last_damper_force[0], last_force1=self._last_damper_force[1])
        cb.set(law_filter=getattr(self.controller, "filtered", 0.0))
        if self.drive is not None:
            cb.set(current=self.drive.current, integral=self.drive.integral, voltage=self.drive.voltage)
        for i, damper in enumerate(self._mr):
            cb.set(**{f"y{i}": damper.state[0], f"z{i}": damper.state[1], f"u{i}": damper.state[2]})
            cb.set(**{f"force{i}": damper.force})
        cb.set(bingham_u0=self._bingham_u[0], bingham_u1=self._bingham_u[1])
        cb.set_slots(steps=self._steps)

    def _store_native(self) -> None:
        """The native callback's element states back into the Python objects."""
        cb = self._native
        self.volts, self.active_force = cb.get("volts"), cb.get("active_force")
        self._active_per_damper = cb.get("active_per_damper")
        self._last_damper_force = np.array([cb.get("last_force0"), cb.get("last_force1")])
        if self.controller is not None and hasattr(self.controller, "filtered"):
            self.controller.filtered = cb.get("law_filter")
        if self.drive is not None:
            self.drive.current = cb.get("current")
            self.drive.integral = cb.get("integral")
            self.drive.voltage = cb.get("voltage")
        for i, damper in enumerate(self._mr):
            damper.state = (cb.get(f"y{i}"), cb.get(f"z{i}"), cb.get(f"u{i}"))
            damper.force = cb.get(f"force{i}")
        self._bingham_u = [cb.get("bingham_u0"), cb.get("bingham_u1")]
        self._steps = int(cb.slots[callbacks.Slot.steps])

    def log_controls(self, steps: int) -> np.ndarray:
        """The controls the native callback sets at each of the next ``steps`` steps, filled
        as the next run goes (for ``washsim3d bench``: replayed without callbacks)."""
        if self._native is None:
            raise InputError("compiled", False, "the native callback (controls are logged there)")
        self._steps = 0
        return self._native.log_controls(steps)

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
            self.volts = min(max(command.volts, 0.0), V_MAX)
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
                damper.force = _force(y, z, u, x, v, damper.k1, damper.x0, *damper.args) - damper.static_force
                d.ctrl[damper.actuator] = -damper.force  # resists extension
                substeps = spencer_substeps(self._mr_params, dt, speed=v)
                damper.state = _rk4(y, z, u, x, v, self.volts, dt, substeps, *damper.args)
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
        if self._native is None:
            mujoco.set_mjcb_control(self._control)
            try:
                yield
            finally:
                mujoco.set_mjcb_control(None)
            return
        self._load_native()
        self._native.install()
        try:
            yield
        finally:
            self._native.remove()
            self._store_native()

    # --- measurements ---------------------------------------------------------------------
    def _passive_damper_forces(self) -> np.ndarray:
        """The dampers' own resistance (viscous + MR), without the active force: the load cells."""
        d = self.washer.data
        viscous = np.array([self.model.tendon_damping[t] * d.ten_velocity[t] for t in self._damper_tendons])
        if self._mr:
            viscous += np.array([dm.force for dm in self._mr])
        return viscous

    # element outputs recorded with each sample (the drive, the dampers' callback part)
    OUTPUTS = ("volts", "active_force", "active_per_damper", "current", "voltage")
    OUTPUTS += ("mr_force0", "mr_force1", "filtered0", "filtered1")

    def _outputs(self) -> np.ndarray:
        if self._native is not None:
            return self._native.state[self._native_index]
        drive = self.drive
        forces = [dm.force for dm in self._mr] or [0.0, 0.0]
        if self._mr:
            filtered = [dm.state[2] for dm in self._mr]
        elif self.params.suspension.damper_kind == "bingham":
            filtered = list(self._bingham_u)
        else:
            filtered = [0.0, 0.0]
        return np.array(
            [
                self.volts,
                self.active_force,
                self._active_per_damper,
                drive.current if drive else 0.0,
                drive.voltage if drive else 0.0,
                *forces,
                *filtered,
            ]
        )

    def _native_outputs(self) -> np.ndarray:
        """Where OUTPUTS lie in the native callback's state."""
        bingham = self.params.suspension.damper_kind == "bingham"
        filtered = ("bingham_u0", "bingham_u1") if bingham else ("u0", "u1")
        keys = ("volts", "active_force", "active_per_damper", "current", "voltage", "force0", "force1")
        return np.array([callbacks.State[k] for k in (*keys, *filtered)])

    def _signals(self, frames: Frames, outputs: np.ndarray) -> dict[str, np.ndarray]:
        """The named signals (SIGNAL_UNITS) of recorded frames and element outputs."""
        w, m = self.washer, self.model
        out = dict(zip(self.OUTPUTS, outputs.T, strict=True))
        if not self._mr:
            out["mr_force0"] = out["mr_force1"] = np.zeros(len(frames.time))
        if self.params.suspension.damper_kind not in ("mr", "bingham"):
            out["filtered0"] = out["filtered1"] = np.zeros(len(frames.time))
        tendons, actuators = self._damper_tendons, self._damper_actuators
        velocity = frames.ten_velocity[:, tendons]
        damper_force = (
            frames.tendon_damping[:, tendons] * velocity
            - (frames.actuator_force[:, actuators] - out["active_per_damper"][:, None])
            - frames.tendon_friction[:, tendons]
        )  # viscous + dry friction + callback, resisting extension
        torque = frames.actuator_force[:, w.motor]
        if w.servo >= 0:
            torque = torque + frames.actuator_force[:, w.servo]
        if self.program is not None:
            reference = np.array([self.program.reference(t) for t in frames.time], dtype=float)
        else:
            reference = np.full(len(frames.time), self.hold_rpm, dtype=float)
        pos, quat = w.body_poses(frames)
        accel = m.sensor(names.TUB_ACCEL).adr[0]
        signals = {
            "time": frames.time,
            "reference_rpm": reference,
            "drum_speed_rpm": w.drum_speed(frames.qvel) / RPM,
            "drum_angle_rad": w.drum_angle(frames.qpos),
            "motor_current_a": out["current"],
            "motor_voltage_v": out["voltage"],
            "motor_torque_nm": torque,
            "tub_displacement_m": w.tub_displacement(frames.qpos),
            "tub_rotation_rad": w.tub_rotation(frames.qpos),
            "tub_acceleration_m_s2": frames.sensordata[:, accel : accel + 3],
            "cabinet_position_m": w.cabinet_position(frames.qpos),
            "cabinet_yaw_rad": w.cabinet_yaw(frames.qpos),
            "damper_stroke_m": w.damper_strokes(frames.ten_length) - self._home_lengths,
            "damper_velocity_m_s": velocity,
            "damper_force_n": damper_force,
            "mr_filtered_volts": np.stack([out["filtered0"], out["filtered1"]], axis=1),
            "command_volts": out["volts"],
            "active_force_n": out["active_force"],
            "foot_force_n": w.foot_forces(frames.sensordata),
            "foot_pos_m": w.foot_positions(frames),
            "suspension_force_n": w.suspension_force_on_cabinet(frames),
            "body_pos_m": pos,
            "body_quat_wxyz": quat,
        }
        return {k: np.ascontiguousarray(signals[k]) for k in SIGNAL_UNITS}

    def run(
        self,
        duration_s: float | None = None,
        *,
        progress: Callable[[float], None] | None = None,
        progress_every_s: float = 1.0,
    ) -> Trajectory:
        """Step to ``duration_s`` (default: the program's length), sampling every sample_dt.

        ``progress(t)`` is called about every ``progress_every_s`` simulated seconds.

        Raises :class:`~washsim3d.errors.SimulationDiverged` on a physics fault
        (washsim3d.health) and :class:`~washsim3d.errors.SimulationInterrupted`, with the
        trajectory so far, on Ctrl-C.
        """
        if duration_s is None:
            if self.program is None:
                raise InputError("duration_s", None, "a duration when the drum is held at a speed")
            duration_s = self.program.duration_s
        if not duration_s > 0:
            raise InputError("duration_s", duration_s, "a duration > 0 s")
        m, d = self.model, self.washer.data
        steps = int(round(duration_s / m.opt.timestep))
        every = self.sample_every
        report_every = max(1, int(round(progress_every_s / m.opt.timestep)))
        health_every = max(1, int(round(0.1 / (every * m.opt.timestep))))  # samples: ~0.1 s
        n_samples = steps // every + 1  # a sample every sample_dt, from t = 0
        recorder = _Recorder(self, n_samples)
        mujoco.mj_forward(m, d)  # before installing: a callback call advances element states
        watchdog = Watchdog(self.washer, self.params)
        done, checks = 0, 0
        with self._callbacks():
            recorder.capture()
            try:
                while done < steps:
                    chunk = min(every, steps - done)
                    mujoco.mj_step(m, d, chunk)  # the callback runs at every step
                    done += chunk
                    watchdog.on_sample()
                    if recorder.count % health_every == 0 or done == steps:
                        checks += 1
                        watchdog.check(geometry=checks % 10 == 0 or done == steps)
                        if self._native is not None:
                            self._native.check_clock()
                    if chunk == every:
                        recorder.capture()
                    if progress is not None and done % report_every < chunk:
                        progress(d.time)
            except KeyboardInterrupt:  # Ctrl-C, or SIGTERM turned into it by the CLI
                partial = recorder.trajectory()
                raise SimulationInterrupted(float(partial["time"][-1]), partial) from None
        return recorder.trajectory()

    def _reference(self, time: float) -> float | None:
        return self.program.reference(time) if self.program is not None else self.hold_rpm


class _Recorder:
    """Samples of a run: raw frames (cheap to copy) in blocks of ``BLOCK`` samples, each
    block turned into the named signals when full, so raw data never piles up (a 30-minute
    run keeps 105 MB of signals, not 400 MB of frames)."""

    BLOCK = 2048

    def __init__(self, sim: Simulation, n_samples: int) -> None:
        self.sim, self.n = sim, n_samples
        block = min(n_samples, self.BLOCK)
        self.frames = sim.washer.new_frames(block)
        self.outputs = np.empty((block, len(sim.OUTPUTS)))
        self.signals: dict[str, np.ndarray] | None = None
        self.count = 0  # samples taken
        self._pending = 0  # of them, still raw in the block

    def capture(self) -> None:
        self.sim.washer.capture(self.frames, self._pending)
        self.outputs[self._pending] = self.sim._outputs()
        self._pending += 1
        self.count += 1
        if self._pending == len(self.frames.time):
            self._flush()

    def _flush(self) -> None:
        k = self._pending
        if k == 0:
            return
        part = self.sim._signals(self.frames.trimmed(k), self.outputs[:k])
        if self.signals is None:
            self.signals = {name: np.empty((self.n, *v.shape[1:]), v.dtype) for name, v in part.items()}
        start = self.count - k
        for name, values in part.items():
            self.signals[name][start : start + k] = values
        self._pending = 0

    def trajectory(self) -> Trajectory:
        """The signals of every sample taken so far."""
        self._flush()
        return Trajectory(signals={k: v[: self.count] for k, v in self.signals.items()})
