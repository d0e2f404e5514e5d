"""The control callback compiled: drive, MR dampers and controller in one native function.

MuJoCo calls ``mjcb_control`` once a physics step. A Python callback costs the GIL, the
crossing and about 1 µs per numpy operation (~50 µs a step for two MR dampers, the PI
drive and a controller); this module runs the same laws as one numba ``cfunc`` that
MuJoCo calls without the GIL, so ``mj_step(m, d, n)`` runs n steps without Python.

The laws are not written twice: the Spencer kernels (elements), the drive step (drive),
the program table (programs) and the controller laws (controllers) are plain functions
marked ``register_jitable``; the Python callback (``Simulation``, ``compiled=False``)
calls them interpreted, this one compiled. tests/test_callbacks.py checks the two give
the same forces and trajectory to round-off.

Data flow: the callback receives only (mjModel*, mjData*). What it needs is in two
arrays owned by :class:`CompiledCallback`: ``slots`` (int64: addresses of the MjData /
MjModel arrays and of ``state``, indices, counters) and ``state`` (float64: element
states, constants, outputs). The address of ``slots`` goes in a process-wide table that
the trampoline, compiled once per process, reads (callbacks are process-global anyway:
one simulation per process at a time).
"""

from __future__ import annotations

import ctypes
import math
from enum import IntEnum

import mujoco
import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

from washsim3d import controllers as ctl
from washsim3d.drive import drive_step
from washsim3d.elements import _force_fast, _rk4_fast, _substeps
from washsim3d.programs import reference_from_table

# --- layout ---------------------------------------------------------------------------
# (numba reads IntEnum members as compile-time constants)
Slot = IntEnum(
    "Slot",
    [
        "data",  # the MjData this callback serves (others are left alone)
        *("qpos", "qvel", "ctrl", "ten_length", "ten_velocity", "sensordata"),  # MjData arrays
        *("tendon_damping", "tendon_frictionloss"),  # MjModel arrays (Bingham writes them)
        *("state", "program", "n_program", "law_constants", "n_law_constants"),  # our arrays
        *("motor", "drum_v", "slide_zq", "slide_zv", "cabinet_vz", "accel_z"),  # indices, -1: none
        *("tendon0", "tendon1", "actuator0", "actuator1"),
        *("damper_kind", "law", "ctrl_every", "steps", "has_drive"),
        *("nu", "ctrl_log", "ctrl_log_rows"),  # optional: the controls of every step, for replays
    ],
    start=0,
)
"""int64 slots: addresses, indices and counters."""

State = IntEnum(
    "State",
    [
        *("time", "dt", "volts", "active_force", "active_per_damper", "lean", "gravity"),
        *("last_force0", "last_force1", "law_filter"),  # load cells; controller filter state
        *("current", "integral", "voltage", "r", "ell", "k_m", "k_t", "i_max", "kp", "ki"),  # drive
        *("home0", "y0", "z0", "u0", "force0", "home1", "y1", "z1", "u1", "force1"),  # MR dampers
        *("static", "k1", "x0", "c0a", "c0b", "k0", "c1a", "c1b", "alpha_a", "alpha_b"),
        *("gamma", "beta", "a", "n", "eta", "sub_rate", "sub_z", "sub_rest"),
        *("fc_a", "fc_b", "c0_a", "c0_b", "f0", "b_eta", "bingham_u0", "bingham_u1"),  # Bingham
    ],
    start=0,
)
"""float64 state: element states, constants and outputs."""

KIND_NATIVE, KIND_MR, KIND_BINGHAM = 0, 1, 2
NO_LAW = -1
N_SLOTS, N_STATE = len(Slot), len(State)
MR_STRIDE = State.home1 - State.home0


def _pointer_at(dtype: types.Type) -> object:
    """An intrinsic: the ``dtype`` pointer at an integer address."""

    @intrinsic
    def pointer(typingctx, address):  # noqa: ANN001, ANN202
        sig = types.CPointer(dtype)(types.int64)

        def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return sig, codegen

    return pointer


_f64_array = _pointer_at(types.float64)
_i64_array = _pointer_at(types.int64)


@intrinsic
def _address(typingctx, pointer):  # noqa: ANN001, ANN202
    sig = types.int64(types.voidptr)

    def codegen(context, builder, signature, args):  # noqa: ANN001, ANN202
        return builder.ptrtoint(args[0], context.get_value_type(types.int64))

    return sig, codegen


@numba.njit(cache=True)
def _law(code, k, filt, time, drum_speed, accel, x, v, cabinet_v, damper_force):  # noqa: ANN001, ANN202
    """(volts, force, filter state) of controller law ``code`` with constants ``k``."""
    if code == ctl.LAW_CONSTANT:
        return k[0], 0.0, filt
    if code == ctl.LAW_SCHEDULED:
        return ctl.scheduled_volts(drum_speed, k), 0.0, filt
    if code == ctl.LAW_SKYHOOK_ON_OFF:
        return ctl.skyhook_on_off(v, cabinet_v, k[0], k[1]), 0.0, filt
    if code == ctl.LAW_SKYHOOK_CONTINUOUS:
        return ctl.skyhook_continuous(v, cabinet_v, k[0], k[1]), 0.0, filt
    if code == ctl.LAW_GROUNDHOOK:
        return ctl.groundhook(v, cabinet_v, k[0]), 0.0, filt
    if code == ctl.LAW_LYAPUNOV:
        return ctl.lyapunov(x, v, damper_force, k[0], k[1]), 0.0, filt
    if code == ctl.LAW_BANG_BANG:
        return ctl.bang_bang(x, v, damper_force, k[0]), 0.0, filt
    if code == ctl.LAW_CLIPPED_OPTIMAL:
        return ctl.clipped_optimal(x, v, damper_force, k[0], k[1]), 0.0, filt
    if code == ctl.LAW_ACCELERATION_FEEDBACK:
        filt, force = ctl.acceleration_feedback(accel, filt, k[0], k[1], k[2])
        return 0.0, force, filt
    return 0.0, 0.0, filt  # passive


@numba.njit(cache=True)
def control_step(slots_address, data_address):  # noqa: ANN001, ANN201
    """One control-callback call: the same sequence as Simulation's Python callback."""
    c = numba.carray(_i64_array(slots_address), N_SLOTS)
    if data_address != c[Slot.data]:
        return
    s = numba.carray(_f64_array(c[Slot.state]), N_STATE)
    qpos = _f64_array(c[Slot.qpos])  # raw pointers: every index is an id of the same compiled model
    qvel = _f64_array(c[Slot.qvel])
    ctrl = _f64_array(c[Slot.ctrl])
    ten_length = _f64_array(c[Slot.ten_length])
    ten_velocity = _f64_array(c[Slot.ten_velocity])
    sensordata = _f64_array(c[Slot.sensordata])
    damping = _f64_array(c[Slot.tendon_damping])
    frictionloss = _f64_array(c[Slot.tendon_frictionloss])
    dt = s[State.dt]
    tendons = (c[Slot.tendon0], c[Slot.tendon1])
    actuators = (c[Slot.actuator0], c[Slot.actuator1])

    # controller, every ctrl_every steps; its command is held in between
    if c[Slot.law] != NO_LAW and c[Slot.steps] % c[Slot.ctrl_every] == 0:
        k = numba.carray(_f64_array(c[Slot.law_constants]), c[Slot.n_law_constants])
        x = qpos[c[Slot.slide_zq]] if c[Slot.slide_zq] >= 0 else 0.0
        v = qvel[c[Slot.slide_zv]] if c[Slot.slide_zv] >= 0 else 0.0
        cabinet_v = qvel[c[Slot.cabinet_vz]] if c[Slot.cabinet_vz] >= 0 else 0.0
        drum = qvel[c[Slot.drum_v]] if c[Slot.drum_v] >= 0 else 0.0
        accel = sensordata[c[Slot.accel_z]] - s[State.gravity]
        damper_force = (s[State.last_force0] + s[State.last_force1]) * s[State.lean]
        volts, force, filtered = _law(
            c[Slot.law], k, s[State.law_filter], s[State.time], drum, accel, x, v, cabinet_v, damper_force
        )
        s[State.law_filter] = filtered
        s[State.volts] = min(max(volts, 0.0), ctl.V_MAX)
        s[State.active_force] = force
        s[State.active_per_damper] = force / (2.0 * s[State.lean])
    c[Slot.steps] += 1

    if c[Slot.has_drive]:
        program = numba.carray(_f64_array(c[Slot.program]), (c[Slot.n_program], 8))
        speed = qvel[c[Slot.drum_v]] if c[Slot.drum_v] >= 0 else 0.0
        current, integral, voltage, torque = drive_step(
            s[State.current],
            s[State.integral],
            speed,
            reference_from_table(program, s[State.time]),
            dt,
            s[State.r], s[State.ell], s[State.k_m], s[State.k_t], s[State.i_max], s[State.kp], s[State.ki],
        )  # fmt: skip
        s[State.current], s[State.integral], s[State.voltage] = current, integral, voltage
        ctrl[c[Slot.motor]] = torque

    volts = s[State.volts]
    kind = c[Slot.damper_kind]
    for i in range(2):
        tendon, actuator = tendons[i], actuators[i]
        if kind == KIND_MR:
            base = State.home0 + MR_STRIDE * i  # home, y, z, u, force of damper i
            x = ten_length[tendon] - s[base]
            v = ten_velocity[tendon]
            y, z, u = s[base + 1], s[base + 2], s[base + 3]
            args = (
                s[State.c0a], s[State.c0b], s[State.k0], s[State.c1a], s[State.c1b], s[State.alpha_a],
                s[State.alpha_b], s[State.gamma], s[State.beta], s[State.a], s[State.n], s[State.eta],
            )  # fmt: skip
            force = _force_fast(y, z, u, x, v, s[State.k1], s[State.x0], *args) - s[State.static]
            s[base + 4] = force
            ctrl[actuator] = -force  # resists extension
            substeps = _substeps(s[State.sub_rate], s[State.sub_z], s[State.sub_rest], dt, v)
            y, z, u = _rk4_fast(y, z, u, x, v, volts, dt, substeps, *args)
            s[base + 1], s[base + 2], s[base + 3] = y, z, u
        elif kind == KIND_BINGHAM:
            u = s[State.bingham_u0 + i]
            frictionloss[tendon] = s[State.fc_a] + s[State.fc_b] * u
            damping[tendon] = s[State.c0_a] + s[State.c0_b] * u
            ctrl[actuator] = -s[State.f0] + s[State.active_per_damper]
            s[State.bingham_u0 + i] = volts + (u - volts) * math.exp(-s[State.b_eta] * dt)
        else:
            ctrl[actuator] = s[State.active_per_damper]

    if c[Slot.law] != NO_LAW:  # the load cells the next control step reads
        for i in range(2):
            passive = damping[tendons[i]] * ten_velocity[tendons[i]]
            if kind == KIND_MR:
                passive += s[State.force0 + MR_STRIDE * i]
            s[State.last_force0 + i] = passive
    if c[Slot.ctrl_log] != 0 and c[Slot.steps] <= c[Slot.ctrl_log_rows]:
        log = numba.carray(_f64_array(c[Slot.ctrl_log]), (c[Slot.ctrl_log_rows], c[Slot.nu]))
        for j in range(c[Slot.nu]):
            log[c[Slot.steps] - 1, j] = ctrl[j]
    s[State.time] += dt  # as mj_step advances d->time after the callback


_TABLE = np.zeros(1, np.int64)  # the address of the active callback's slots
_TABLE_ADDRESS = _TABLE.ctypes.data
_trampoline = None


def _native_callback() -> ctypes._CFuncPtr:
    """The cfunc MuJoCo calls, compiled on first use in this process (it bakes in the
    address of _TABLE; control_step itself is cached on disk)."""
    global _trampoline
    if _trampoline is None:

        @numba.cfunc(types.void(types.voidptr, types.voidptr))
        def trampoline(m, d):  # noqa: ANN001, ANN202
            table = numba.carray(_i64_array(_TABLE_ADDRESS), 1)
            if table[0] != 0:
                control_step(table[0], _address(d))

        _trampoline = trampoline
    return _trampoline.ctypes


class CompiledCallback:
    """The slots and state of one simulation's compiled callback; install/remove it.

    Built by ``Simulation``, which fills the state from the same objects its Python
    callback uses, and reads the outputs (volts, forces, drive) back from ``state``.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.slots = np.zeros(N_SLOTS, np.int64)
        self.state = np.zeros(N_STATE)
        self._keep: list[np.ndarray] = []  # arrays whose addresses the slots hold
        for name in ("qpos", "qvel", "ctrl", "ten_length", "ten_velocity", "sensordata"):
            self._point(name, getattr(data, name))
        self._point("tendon_damping", model.tendon_damping)
        self._point("tendon_frictionloss", model.tendon_frictionloss)
        self._point("state", self.state)
        self.slots[Slot["data"]] = data._address
        self.slots[Slot["ctrl_every"]] = 1
        self.slots[Slot["law"]] = NO_LAW
        self.state[State["dt"]] = model.opt.timestep

    def _point(self, slot: str, array: np.ndarray) -> None:
        if array.dtype != np.float64 or not array.flags.c_contiguous:
            raise TypeError(f"{slot}: a contiguous float64 array is needed")
        self._keep.append(array)
        self.slots[Slot[slot]] = array.ctypes.data if array.size else 0

    def set(self, **values: float) -> None:
        """Set named state entries (see State)."""
        for key, value in values.items():
            self.state[State[key]] = value

    def set_slots(self, **values: int) -> None:
        for key, value in values.items():
            self.slots[Slot[key]] = value

    def get(self, key: str) -> float:
        return float(self.state[State[key]])

    def set_program(self, table: np.ndarray) -> None:
        table = np.ascontiguousarray(table, dtype=float)
        self._point("program", table)
        self.slots[Slot["n_program"]] = table.shape[0]
        self.slots[Slot["has_drive"]] = 1

    def log_controls(self, rows: int) -> np.ndarray:
        """From the next step on, every step's ``ctrl`` goes into the returned (rows, nu) array
        (``washsim3d bench`` replays them without callbacks: the very same motion)."""
        log = np.zeros((rows, self.model.nu))
        self._point("ctrl_log", log)
        self.slots[Slot["ctrl_log_rows"]] = rows
        self.slots[Slot["nu"]] = self.model.nu
        self.slots[Slot["steps"]] = 0
        return log

    def set_law(self, code: int, constants: np.ndarray, every: int) -> None:
        constants = np.ascontiguousarray(constants, dtype=float)
        self._point("law_constants", constants)
        self.slots[Slot["n_law_constants"]] = constants.size
        self.slots[Slot["law"]] = code
        self.slots[Slot["ctrl_every"]] = every

    def install(self) -> None:
        self.state[State["time"]] = self.data.time
        _TABLE[0] = self.slots.ctypes.data
        mujoco.set_mjcb_control(_native_callback())

    def remove(self) -> None:
        mujoco.set_mjcb_control(None)
        _TABLE[0] = 0

    def check_clock(self) -> None:
        """The callback's clock must equal MuJoCo's: one call per step, nothing else."""
        if self.state[State["time"]] != self.data.time:
            raise RuntimeError(
                f"compiled callback out of step: its clock {self.state[State['time']]!r} s, "
                f"MuJoCo's {self.data.time!r} s (was mj_forward called during the run?)"
            )
