"""Time-domain simulation of the 3D washer with its callback elements.

Elements with state or laws MuJoCo lacks (the MR dampers, the motor electrics and its PI
speed control) and the controller run in MuJoCo's control callback
(``mujoco.set_mjcb_control``), installed after compiling and removed after the run
(callbacks are process-global: one simulation per process at a time). Their forces
enter through actuators (damper tendons, drum hinge). Linear springs, viscous damping
and dry friction stay native in the model.

One element step (:mod:`washsim3d.sim.element_step`) does that work; :mod:`washsim3d.sim.callback`
binds it natively (default: MuJoCo steps from sample to sample without Python) or in
Python (the reference, and the only path for a controller without a compiled law), and
installs it for the run. Samples copy raw MjData arrays
(:class:`~washsim3d.machine.physics.Frames`); the named signals are derived after the run.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import replace

import mujoco
import numpy as np

from washsim3d.control.controllers import Controller, Measurements, compiled_law
from washsim3d.errors import InputError, SimulationInterrupted
from washsim3d.inputs.programs import Program, program_from_table, reference_from_table
from washsim3d.machine import names
from washsim3d.machine.dampers import BinghamParams, check_voltage, mr_parameter_set, substep_coefficients
from washsim3d.machine.drive import MotorParams, PIParams, kernel_args
from washsim3d.machine.geometry import wall_clearances
from washsim3d.machine.model import FULL, Constraints, build_model
from washsim3d.machine.params import MachineParams
from washsim3d.machine.physics import Frames, Washer
from washsim3d.sdof import RPM
from washsim3d.sim import callback
from washsim3d.sim.element_step import (
    EXTERNAL_LAW,
    HARMONIC_BASIS,
    KIND_BINGHAM,
    KIND_MR,
    KIND_NATIVE,
    SPENCER_COEFFICIENTS,
    TRACKED_FORCES,
    Slot,
    State,
)
from washsim3d.sim.laundry_hold import LaundryHold
from washsim3d.sim.supervisor import Supervisor, program_table, supervisor_for, used_rows
from washsim3d.sim.watchdog import Watchdog
from washsim3d.trajectory import SIGNAL_UNITS, Trajectory


def element_tables(
    model: mujoco.MjModel,
    washer: Washer,
    params: MachineParams,
    *,
    volts: float,
    drive: tuple[MotorParams, PIParams] | None,
    bingham: BinghamParams,
    home_lengths: np.ndarray,
) -> callback.ElementTables:
    """The element step's tables for this compiled machine, built in one place: its slots
    (indices into the model), constants and initial states. ``drive``: the motor and its PI
    (a program run), else None; ``home_lengths``: the damper tendons' lengths at home (2,) m."""
    m, w = model, washer
    tendons = [m.tendon(t).id for t in names.DAMPERS]
    actuators = [m.actuator(a).id for a in names.DAMPER_FORCES]
    tables = callback.ElementTables(m, w.data)
    kind = params.suspension.damper_kind
    tables.set_slots(
        **w.vertical_addresses(),
        slide_yq=w.tub_slide_addresses()[1],
        accel_z=m.sensor(names.TUB_ACCEL).adr[0] + 2,
        tendon0=tendons[0],
        tendon1=tendons[1],
        actuator0=actuators[0],
        actuator1=actuators[1],
        damper_kind={"mr": KIND_MR, "bingham": KIND_BINGHAM}.get(kind, KIND_NATIVE),
    )
    tables.set(lean=params.suspension.damper_vertical_cosine, gravity=-m.opt.gravity[2], volts=volts)
    if drive is not None:
        constants = ("r", "ell", "k_m", "k_t", "i_max", "kp", "ki")
        tables.set(**dict(zip(constants, kernel_args(*drive), strict=True)))
    if kind == "mr":
        p = mr_parameter_set(params.suspension.damper_mr_set)
        tables.set(**dict(zip(SPENCER_COEFFICIENTS, p.kernel_args(), strict=True)))
        # the accumulator's static force k1 (0 - x0) is carried by the springs: the
        # applied force is taken relative to it, so home stays the equilibrium
        tables.set(static=-p.k1 * p.x0, k1=p.k1, x0=p.x0)
        tables.set(**dict(zip(("sub_rate", "sub_z", "sub_rest"), substep_coefficients(p), strict=True)))
        tables.set(home0=home_lengths[0], home1=home_lengths[1])
    if names.has_sensor(m, names.bumper_pad_force(names.BUMPERS[0])):
        tables.set_bumpers(
            len(names.BUMPERS),
            pads=_sensor_block(m, [names.bumper_pad_force(b) for b in names.BUMPERS], 4),
            stops=_sensor_block(m, [names.bumper_stop_force(b) for b in names.BUMPERS], 3),
        )
    _track_forces(tables, m, w)
    b = bingham
    tables.set(fc_a=b.fc_a, fc_b=b.fc_b, c0_a=b.c0_a, c0_b=b.c0_b, f0=b.f0, b_eta=b.eta)
    return tables


def _sensor_block(model: mujoco.MjModel, sensors: list[str], width: int) -> int:
    """The sensordata address of ``sensors``, which must lie in one block of ``width`` each
    (the element step reads them by offset)."""
    adr = [int(model.sensor(s).adr[0]) for s in sensors]
    if adr != list(range(adr[0], adr[0] + width * len(adr), width)):
        raise RuntimeError(f"the sensors {sensors[0]}... are not one block of {width} (see washer.xml)")
    return adr[0]


def _track_forces(tables: callback.ElementTables, model: mujoco.MjModel, washer: Washer) -> None:
    """Element step 7 (the forces into the cabinet at every step) where the model has
    what it reads: the tub, the stage that fills cfrc_ext at each step (an accelerometer
    asks MuJoCo for it) and, for the floor's force, the four foot sensors in one block."""
    m, w = model, washer
    accelerometer = mujoco.mjtSensor.mjSENS_ACCELEROMETER
    if not any(m.sensor_type == accelerometer):
        return
    feet = [int(m.sensor(s).adr[0]) for s in names.FOOT_FORCES]
    block = feet == list(range(feet[0], feet[0] + 4 * len(feet), 4))
    drum = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, names.DRUM_SPIN)
    drum_q = int(m.jnt_qposadr[drum]) if drum >= 0 else -1
    tables.set_force_tracking(tub_body=w.tub_body, drum_q=drum_q, feet=feet[0] if block else -1)


class Simulation:
    """The washer in time: a drive (program + PI motor, or an ideal speed hold) and dampers.

    ``program`` runs the motor model under PI control; without it the drum is held at
    ``hold_rpm`` by the ideal speed servo. ``volts`` is the constant MR command (0-2.25 V);
    a ``controller`` (washsim3d.control.controllers) instead sets the voltage and an active vertical
    force on the tub (applied along the damper tendons) every ``controller.ctrl_dt``.
    ``compiled``: run the native binding of the element step (None: whenever the controller
    has a compiled law) or the Python binding (False). ``check_walls``: the watchdog stops a
    run whose tub passes through the cabinet (off only for studies of the suspension alone,
    such as the SDOF validation, whose reduction has no cabinet walls).

    The element states (drive, MR dampers, controller filter) live in one place, the
    element tables (``self.tables``); ``volts``, ``active_force`` and ``steps`` read them.

    >>> import washsim3d as ws
    >>> sim = ws.Simulation(ws.parameter_set("thesis_2002"), hold_rpm=180.0)
    >>> trajectory = sim.run(0.5)                 # 0.5 s at 180 rpm
    >>> trajectory["tub_displacement_m"].shape    # 51 samples of the tub's (x, y, z) [m]
    (51, 3)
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
        check_walls: bool = True,
    ) -> None:
        if (program is None) == (hold_rpm is None):
            raise InputError("program", program, "either a program or a hold speed, not both or neither")
        callback.refuse_if_busy()
        if params.physics.integrator == "RK4":
            raise InputError(
                "physics.integrator",
                "RK4",
                "implicitfast, implicit or Euler (RK4 calls the element step 4 times a step)",
            )
        if program is not None:
            params = replace(params, drum=replace(params.drum, servo_gain=0.0))
        self.params = params
        self.program = program
        self.hold_rpm = hold_rpm
        self.check_walls = check_walls
        self.model = build_model(params, constraints=constraints)
        self.washer = Washer(self.model)
        self.washer.reset_home()
        self.controller = controller
        ctrl_every = 1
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
                ctrl_every = int(round(ratio))
        self.sample_every = max(1, int(round(sample_dt / self.model.opt.timestep)))
        self._damper_tendons = [self.model.tendon(t).id for t in names.DAMPERS]
        self._damper_actuators = [self.model.actuator(a).id for a in names.DAMPER_FORCES]
        self._home_lengths = self.washer.tendon_lengths(names.DAMPERS)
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
        self.tables = element_tables(
            self.model,
            self.washer,
            self.params,
            volts=check_voltage(volts, field="volts"),
            drive=(motor or MotorParams(), pi or PIParams()) if program is not None else None,
            bingham=bingham or BinghamParams(),
            home_lengths=self._home_lengths,
        )
        self.supervisor: Supervisor | None = None
        if program is not None:  # a supervisor rewrites the run's own copy of the table
            self.tables.set_program(program_table(controller, self.program.table))
            every_s = self.sample_every * self.model.opt.timestep
            self.supervisor = supervisor_for(controller, self.tables.program, sample_dt=every_s)
        if law is not None:
            self.tables.set_law(*law, every=ctrl_every)
        elif controller is not None:  # its law exists only in Python: the binding calls it
            self.tables.set_law(EXTERNAL_LAW, np.zeros(0), every=ctrl_every)
        # a laundry load's lumps held to the drum in the spin (issue 24 item 3), None: none
        self.laundry_hold: LaundryHold | None = None
        if params.load.laundry and params.load.lump_hold_froude > 0:
            every_s = self.sample_every * self.model.opt.timestep
            self.laundry_hold = LaundryHold(self.model, self.washer.data, params, sample_dt=every_s)
        self._callback = None
        if self.compiled:
            callback.native_callback()  # compiled now (once per process), not as the run starts
        else:
            self._callback = callback.python_callback(
                self.tables, controller=controller if law is None else None, measure=self.measurements
            )

    @contextlib.contextmanager
    def stepper(self) -> Iterator[Simulation]:
        """The element step installed as :meth:`run` installs it (native or Python binding),
        for a rig that drives ``mujoco.mj_step(sim.model, sim.washer.data)`` itself::

            with sim.stepper():
                mujoco.mj_step(sim.model, sim.washer.data, 100)

        One simulation's callback at a time per process (:func:`callback.installed`)."""
        with callback.installed(self.tables, self._callback):
            yield self

    @property
    def program_as_run(self) -> Program | None:
        """The program the drive followed (a supervisor may have rewritten it), None: held speed."""
        if self.program is None:
            return None
        return program_from_table(self.program.name, used_rows(self.tables.program))

    @property
    def volts(self) -> float:
        """The MR command now (V)."""
        return self.tables.get("volts")

    @property
    def active_force(self) -> float:
        """The active vertical force on the tub now (N)."""
        return self.tables.get("active_force")

    @property
    def steps(self) -> int:
        """Physics steps taken (element step calls)."""
        return int(self.tables.slots[Slot.steps])

    def log_controls(self, steps: int) -> np.ndarray:
        """The controls the native callback sets at each of the next ``steps`` steps, filled
        as the next run goes (for ``washsim3d bench``: replayed without callbacks)."""
        if not self.compiled:
            raise InputError("compiled", False, "the native callback (controls are logged there)")
        return self.tables.log_controls(steps)

    def measurements(self) -> Measurements:
        """What a real machine's sensors give now (vertical components; see controllers)."""
        w, d, t = self.washer, self.washer.data, self.tables
        return Measurements(
            time=d.time,
            drum_speed=w.drum_speed(),
            tub_acceleration=float(d.sensordata[t.slots[Slot.accel_z]] - t.get("gravity")),
            tub_displacement=float(w.tub_displacement()[2]),
            tub_velocity=float(w.tub_velocity()[2]),
            cabinet_velocity=w.cabinet_vertical_velocity(),
            vertical_damper_force=(t.get("last_force0") + t.get("last_force1")) * t.get("lean"),
        )

    # element outputs recorded with each sample (the drive, the dampers' callback part)
    OUTPUTS = ("volts", "active_force", "active_per_damper", "current", "voltage")
    OUTPUTS += ("mr_force0", "mr_force1", "filtered0", "filtered1")
    BUMPER_OUTPUTS = ("bumper_peak", "bumper_impulse", "bumper_deflection")
    PEAK_OUTPUTS = ("peak_amplitude", "peak_f_ver", "peak_f_hor", "peak_floor")
    PEAK_OUTPUTS += tuple(f"peak_normal{i}" for i in range(4))
    PEAK_OUTPUTS += tuple(f"h_{b}" for b in HARMONIC_BASIS)
    PEAK_OUTPUTS += tuple(f"h_{f}_{b}" for f in TRACKED_FORCES for b in ("1", "sin", "cos"))
    """Peaks and sums since the previous sample (the tub's amplitude, the forces into the
    cabinet, their 1x sums; element step 6 and 7): cleared after each read."""
    """Per bumper, since the previous sample: cleared after each read (the recorder)."""

    def _output_index(self) -> np.ndarray:
        """Where OUTPUTS lie in the element state."""
        bingham = self.params.suspension.damper_kind == "bingham"
        filtered = ("bingham_u0", "bingham_u1") if bingham else ("u0", "u1")
        keys = ("volts", "active_force", "active_per_damper", "current", "voltage", "force0", "force1")
        return np.array([State[k] for k in (*keys, *filtered)])

    def _bumper_index(self) -> np.ndarray:
        """Where the bumpers' peak, impulse and deflection lie in the element state, (3 n,)
        in BUMPER_OUTPUTS-major order, then the PEAK_OUTPUTS (all cleared after each read)."""
        n = len(names.BUMPERS)
        bumpers = [State[f"{k}{i}"] for k in self.BUMPER_OUTPUTS for i in range(n)]
        return np.array([*bumpers, *(State[k] for k in self.PEAK_OUTPUTS)])

    def _signals(self, frames: Frames, outputs: np.ndarray, bumpers: np.ndarray) -> dict[str, np.ndarray]:
        """The named signals (SIGNAL_UNITS) of recorded frames, element outputs (k, OUTPUTS)
        and bumper outputs (k, 3 x bumpers)."""
        w, m = self.washer, self.model
        out = dict(zip(self.OUTPUTS, outputs.T, strict=True))
        n_pads = 3 * len(names.BUMPERS)
        peaks, bumpers = bumpers[:, n_pads:], bumpers[:, :n_pads]
        peak, impulse, deflection = bumpers.reshape(len(bumpers), 3, len(names.BUMPERS)).transpose(1, 0, 2)
        if self.params.suspension.damper_kind != "mr":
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
            table = self.tables.program  # as run (a supervisor may have rewritten its future)
            reference = np.array([reference_from_table(table, t) for t in frames.time], dtype=float)
        else:
            reference = np.full(len(frames.time), self.hold_rpm, dtype=float)
        pos, quat = w.body_poses(frames)
        unbalance, unbalance_axial = w.unbalance(frames)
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
            "laundry_pos_m": frames.laundry_xpos,
            "unbalance_kg_m": unbalance,
            "unbalance_axial_m": unbalance_axial,
            "bumper_force_n": peak,
            "bumper_impulse_ns": impulse,
            "bumper_deflection_m": deflection,
            "tub_peak_amplitude_m": peaks[:, 0],
            "f_ver_peak_n": peaks[:, 1],
            "f_hor_peak_n": peaks[:, 2],
            "floor_friction_peak_n": peaks[:, 3],
            "foot_normal_peak_n": peaks[:, 4:8],
            "harmonic_basis_sums": peaks[:, 8 : 8 + len(HARMONIC_BASIS)],
            "harmonic_force_sums_n": peaks[:, 8 + len(HARMONIC_BASIS) :].reshape(-1, len(TRACKED_FORCES), 3),
        }
        signals["wall_clearance_m"] = wall_clearances(signals, self.params)
        return {k: np.ascontiguousarray(signals[k]) for k in SIGNAL_UNITS}

    def run(
        self,
        duration_s: float | None = None,
        *,
        progress: Callable[[float], None] | None = None,
        progress_every_s: float = 1.0,
        observer: Callable[[Callable[[], Trajectory]], None] | None = None,
    ) -> Trajectory:
        """Step to ``duration_s`` (default: the program's length), sampling every sample_dt.

        ``progress(t)`` is called about every ``progress_every_s`` simulated seconds.
        ``observer(samples)``, only when given, at each health check (about every 0.1 s
        simulated): ``samples()`` gives the trajectory of the samples taken so far (views:
        read them, do not keep or change them; an observer that skips a call does not pay
        for it), e.g. to stream a live recording (viz.live); the run itself is the same.

        Raises :class:`~washsim3d.errors.SimulationDiverged` on a physics fault
        (washsim3d.sim.watchdog) and :class:`~washsim3d.errors.SimulationInterrupted`, with the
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
        # a run of the whole program follows it when a supervisor makes it longer
        follows = self.program is not None and abs(duration_s - self.program.duration_s) < 1e-9
        planned, added = steps, 0.0
        mujoco.mj_forward(m, d)  # before installing: a callback call advances element states
        mujoco.mj_rnePostConstraint(m, d)  # cfrc_ext now, whether or not a sensor asked for it
        self.tables.start_force_tracking()
        watchdog = Watchdog(self.washer, self.params, walls=self.check_walls)
        done = 0
        with self.stepper():
            recorder.capture()
            try:
                while done < steps:
                    chunk = min(every, steps - done)
                    mujoco.mj_step(m, d, chunk)  # the callback runs at every step
                    done += chunk
                    watchdog.on_sample()
                    if self.supervisor is not None:
                        self.supervisor.on_sample(d.time, self.washer.drum_speed() / RPM)
                        if follows and self.supervisor.added_s != added:
                            added = self.supervisor.added_s
                            steps = planned + int(round(added / m.opt.timestep))
                            recorder.reserve(steps // every + 1)
                    if self.laundry_hold is not None and chunk == every:
                        self.laundry_hold.on_sample()
                    if recorder.count % health_every == 0 or done == steps:
                        watchdog.check()
                        self.tables.check_clock()
                        if observer is not None:
                            observer(recorder.trajectory)
                    if chunk == every:
                        recorder.capture()
                    if progress is not None and done % report_every < chunk:
                        progress(d.time)
            except KeyboardInterrupt:  # Ctrl-C, or SIGTERM turned into it by the CLI
                partial = recorder.trajectory()
                raise SimulationInterrupted(float(partial["time"][-1]), partial) from None
        return recorder.trajectory()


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
        self._output_index = sim._output_index()
        self._bumper_index = sim._bumper_index()
        self.bumpers = np.empty((block, len(self._bumper_index)))
        self.signals: dict[str, np.ndarray] | None = None
        self.count = 0  # samples taken
        self._pending = 0  # of them, still raw in the block

    def capture(self) -> None:
        self.sim.washer.capture(self.frames, self._pending)
        state = self.sim.tables.state
        self.outputs[self._pending] = state[self._output_index]
        self.bumpers[self._pending] = state[self._bumper_index]
        state[self._bumper_index] = 0.0  # each sample holds its own interval
        self._pending += 1
        self.count += 1
        if self._pending == len(self.frames.time):
            self._flush()

    def reserve(self, n_samples: int) -> None:
        """Room for ``n_samples`` in all (a supervisor made the run longer)."""
        if n_samples > self.n and self.signals is not None:
            for name, values in self.signals.items():
                grown = np.empty((n_samples, *values.shape[1:]), values.dtype)
                grown[: self.count - self._pending] = values[: self.count - self._pending]
                self.signals[name] = grown
        self.n = max(self.n, n_samples)

    def _flush(self) -> None:
        k = self._pending
        if k == 0:
            return
        part = self.sim._signals(self.frames.trimmed(k), self.outputs[:k], self.bumpers[:k])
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
