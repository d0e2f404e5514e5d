"""The control callback: the one element step, bound twice, installed through a context.

MuJoCo calls ``mjcb_control`` once a physics step. :mod:`washsim3d.sim.element_step` holds
what that call does; this module binds it two ways:

- **native** (default): ``control_step``, compiled by numba, called from a ``cfunc``
  trampoline without the GIL, so ``mj_step(m, d, n)`` runs n steps without Python. The
  trampoline receives only (mjModel*, mjData*); it reads the address of the active
  simulation's ``slots`` from a process-wide table and builds sized arrays from the
  addresses and sizes the slots hold.
- **Python** (the reference, and the path of a controller whose law only exists in Python,
  e.g. a subclass that changes a law's ``__call__``): :func:`python_callback` runs the
  same function interpreted on numpy views of MjData.

:func:`installed` is the only way in: it refuses while another simulation of this
process holds the callback (the table and ``mjcb_control`` are process-global) and
restores the previous state on exit (dm_control's ``callback_context`` is the model).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

import mujoco
import numba
import numpy as np
from numba import types
from numba.extending import intrinsic

from washsim3d.control.controllers import V_MAX, Command, Controller, Measurements, check_law_constants
from washsim3d.errors import SimulationBusy
from washsim3d.sim.element_step import (
    EXTERNAL_LAW,
    MAX_BUMPERS,
    N_SLOTS,
    N_STATE,
    NO_LAW,
    Slot,
    State,
    element_step,
    empty_log,
)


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
def control_step(slots_address, data_address):  # noqa: ANN001, ANN201
    """The native binding: sized arrays from the slots' addresses, then the element step."""
    c = numba.carray(_i64_array(slots_address), N_SLOTS)
    if data_address != c[Slot.data]:
        return
    f64 = _f64_array
    element_step(
        c,
        numba.carray(f64(c[Slot.state]), N_STATE),
        numba.carray(f64(c[Slot.qpos]), c[Slot.nq]),
        numba.carray(f64(c[Slot.qvel]), c[Slot.nv]),
        numba.carray(f64(c[Slot.ctrl]), c[Slot.nu]),
        numba.carray(f64(c[Slot.ten_length]), c[Slot.ntendon]),
        numba.carray(f64(c[Slot.ten_velocity]), c[Slot.ntendon]),
        numba.carray(f64(c[Slot.sensordata]), c[Slot.nsensordata]),
        numba.carray(f64(c[Slot.tendon_damping]), c[Slot.ntendon]),
        numba.carray(f64(c[Slot.tendon_frictionloss]), c[Slot.ntendon]),
        numba.carray(f64(c[Slot.cfrc_ext]), c[Slot.nbody] * 6),
        numba.carray(f64(c[Slot.program]), (c[Slot.n_program], 8)),
        numba.carray(f64(c[Slot.law_constants]), c[Slot.n_law_constants]),
        numba.carray(f64(c[Slot.ctrl_log]), (c[Slot.ctrl_log_rows], c[Slot.nu])),
    )


def _forget_if_sources_changed(
    dispatcher: numba.core.registry.CPUDispatcher, modules: list[ModuleType]
) -> None:
    """numba's disk cache is keyed on the file that defines a function, not on the files
    its callees come from: an edit of the element step alone would leave the compiled
    callback stale (reading the state with the old layout). So the cache also records a
    digest of those sources and is flushed when it changes."""
    digest = hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in modules)).hexdigest()
    stamp = Path(dispatcher._cache.cache_path) / f"{dispatcher.__name__}.sources"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        dispatcher._cache.flush()
        stamp.write_text(digest)
    except OSError:  # a read-only install: numba then does not cache either
        pass


_ELEMENT_STEP_SOURCES = (
    *("washsim3d.sim.element_step", "washsim3d.control.controllers", "washsim3d.inputs.programs"),
    *("washsim3d.machine.names", "washsim3d.machine.dampers", "washsim3d.machine.drive"),
)
"""The modules whose functions the element step compiles in (its imports)."""
_forget_if_sources_changed(control_step, [sys.modules[name] for name in _ELEMENT_STEP_SOURCES])

_TABLE = np.zeros(1, np.int64)  # the address of the active native callback's slots
_TABLE_ADDRESS = _TABLE.ctypes.data
_BUSY = threading.Lock()  # held while a simulation of this process has the callback
_trampoline = None


def native_callback() -> ctypes._CFuncPtr:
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


class ElementTables:
    """The slots and state one simulation's element step reads and writes.

    Every array whose address a slot holds is kept here (alive and unmoved), and every
    index is checked against the model's sizes when it is set, so the native binding
    never reads outside an array.
    """

    # each index slot, the size slot it indexes, and whether -1 (the model lacks it) is allowed
    INDEX_SIZES = {
        "motor": ("nu", True), "drum_v": ("nv", True), "slide_zq": ("nq", True),
        "slide_zv": ("nv", True), "slide_yq": ("nq", True), "cabinet_vz": ("nv", True),
        "accel_z": ("nsensordata", False), "tub_body": ("nbody", True), "drum_q": ("nq", True),
        "tendon0": ("ntendon", False), "tendon1": ("ntendon", False),
        "actuator0": ("nu", False), "actuator1": ("nu", False),
    }  # fmt: skip

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.slots = np.zeros(N_SLOTS, np.int64)
        self.state = np.zeros(N_STATE)
        self.program = np.zeros((0, 8))
        self.law_constants = np.zeros(0)
        self.log = empty_log(model.nu)
        self._keep: dict[str, np.ndarray] = {}
        for name in ("qpos", "qvel", "ctrl", "ten_length", "ten_velocity", "sensordata"):
            self._point(name, getattr(data, name))
        self._point("cfrc_ext", data.cfrc_ext)
        self._point("tendon_damping", model.tendon_damping)
        self._point("tendon_frictionloss", model.tendon_frictionloss)
        self._point("state", self.state)
        self._point("program", self.program)
        self._point("law_constants", self.law_constants)
        self._point("ctrl_log", self.log)
        sizes = {"nq": model.nq, "nv": model.nv, "nu": model.nu, "ntendon": model.ntendon}
        sizes["nbody"] = model.nbody
        self.set_slots(**sizes, nsensordata=model.nsensordata, data=data._address)
        self.set_slots(ctrl_every=1, law=NO_LAW, bumper_stops=-1, slide_yq=-1)
        self.set_slots(tub_body=-1, drum_q=-1, feet=-1)
        self.state[State.dt] = model.opt.timestep

    def _point(self, slot: str, array: np.ndarray) -> None:
        if array.dtype != np.float64 or not array.flags.c_contiguous:
            raise TypeError(f"{slot}: a contiguous float64 array is needed")
        self._keep[slot] = array
        self.slots[Slot[slot]] = array.ctypes.data if array.size else 0

    def set(self, **values: float) -> None:
        """Set named state entries (see element_step.State)."""
        for key, value in values.items():
            self.state[State[key]] = value

    def get(self, key: str) -> float:
        return float(self.state[State[key]])

    def set_slots(self, **values: int) -> None:
        """Set named slots (see element_step.Slot); indices are checked against the model."""
        for key, value in values.items():
            if key in self.INDEX_SIZES:
                size, optional = self.INDEX_SIZES[key]
                if not (0 <= value < self.slots[Slot[size]] or (optional and value == -1)):
                    raise IndexError(f"slot {key} = {value}: outside 0..{self.slots[Slot[size]] - 1}")
            self.slots[Slot[key]] = value

    def set_bumpers(self, n: int, *, pads: int, stops: int = -1) -> None:
        """The ``n`` bumpers' contact sensors: ``pads``, the sensordata address of the pads'
        block (n of force (3,) N and depth m); ``stops``, that of the solid stops' net forces
        (n (3,) N, added to the pads'), -1: none."""
        if n > MAX_BUMPERS:
            raise IndexError(f"{n} bumpers: at most {MAX_BUMPERS}")
        if n and not (0 <= pads and pads + 4 * n <= self.slots[Slot.nsensordata]):
            raise IndexError(f"bumper pad sensors at sensordata {pads}: outside the model's sizes")
        if stops != -1 and not (0 <= stops and stops + 3 * n <= self.slots[Slot.nsensordata]):
            raise IndexError(f"bumper stop sensors at sensordata {stops}: outside the model's sizes")
        self.slots[Slot.bumper_pads] = pads
        self.slots[Slot.bumper_stops] = stops
        self.slots[Slot.n_bumpers] = n

    def set_force_tracking(self, *, tub_body: int, drum_q: int, feet: int) -> None:
        """Track the forces into the cabinet at every step (element step 7): the tub's body
        (its cfrc_ext row), the drum angle's qpos (-1: no 1x sums) and the sensordata
        address of the four foot contact sensors (one block of 4 x (found, force); -1: no
        floor force). :meth:`start_force_tracking` starts each run."""
        if feet != -1 and not (0 <= feet and feet + 16 <= self.slots[Slot.nsensordata]):
            raise IndexError(f"foot sensors at sensordata {feet}: outside the model's sizes")
        self.set_slots(tub_body=tub_body, drum_q=drum_q)
        self.slots[Slot.feet] = feet

    def start_force_tracking(self) -> None:
        """From the data as it is now (after mj_forward and mj_rnePostConstraint): the
        suspension's F_z at the run's start, from which the dynamic vertical force is
        measured, and the drum angle the first step's forces pair with."""
        tub, drum_q = self.slots[Slot.tub_body], self.slots[Slot.drum_q]
        if tub >= 0:
            self.state[State.f_z0] = -self.data.cfrc_ext[tub, 5]
        self.state[State.track_angle] = self.data.qpos[drum_q] if drum_q >= 0 else 0.0

    def set_program(self, table: np.ndarray) -> None:
        table = np.ascontiguousarray(table, dtype=float).reshape(-1, 8)
        self.program = table
        self._point("program", table)
        self.slots[Slot.n_program] = table.shape[0]
        self.slots[Slot.has_drive] = 1

    def set_law(self, code: int, constants: np.ndarray, every: int) -> None:
        """The compiled law ``code`` (controllers.LAW_*, or NO_LAW / EXTERNAL_LAW) on its
        constants, checked to be the size the law reads (repetitive control's delay line
        included), every ``every`` steps."""
        constants = np.ascontiguousarray(constants, dtype=float).ravel()
        check_law_constants(code, constants)
        self.law_constants = constants
        self._point("law_constants", constants)
        self.slots[Slot.n_law_constants] = constants.size
        self.slots[Slot.law] = code
        self.slots[Slot.ctrl_every] = every

    def log_controls(self, rows: int) -> np.ndarray:
        """From the next step on, every step's ``ctrl`` goes into the returned (rows, nu) array
        (``washsim3d bench`` replays them without callbacks: the very same motion)."""
        self.log = np.zeros((rows, self.model.nu))
        self._point("ctrl_log", self.log)
        self.slots[Slot.ctrl_log_rows] = rows
        self.slots[Slot.steps] = 0
        return self.log

    def check_clock(self) -> None:
        """The callback's clock must equal MuJoCo's: one call per step, nothing else."""
        if self.state[State.time] != self.data.time:
            raise RuntimeError(
                f"control callback out of step: its clock {self.state[State.time]!r} s, "
                f"MuJoCo's {self.data.time!r} s (was mj_forward called during the run?)"
            )


def python_callback(
    tables: ElementTables,
    *,
    controller: Controller | None = None,
    measure: Callable[[], Measurements] | None = None,
) -> Callable[[mujoco.MjModel, mujoco.MjData], None]:
    """The Python binding of the element step. ``controller`` (with ``measure``) is a law
    that exists only in Python: it is called every ``ctrl_every`` steps and its command is
    written into the state before the step (tables' law ``EXTERNAL_LAW``)."""
    c, s = tables.slots, tables.state
    if controller is not None and c[Slot.law] != EXTERNAL_LAW:
        raise ValueError("a Python controller needs the tables' law EXTERNAL_LAW")

    def step(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if d._address != c[Slot.data]:  # another model compiling or stepping: not ours
            return
        if controller is not None and c[Slot.steps] % c[Slot.ctrl_every] == 0:
            command: Command = controller(measure())
            s[State.volts] = min(max(command.volts, 0.0), V_MAX)
            s[State.active_force] = command.force
            s[State.active_per_damper] = command.force / (2.0 * s[State.lean])
        element_step(
            c, s, d.qpos, d.qvel, d.ctrl, d.ten_length, d.ten_velocity, d.sensordata,
            m.tendon_damping, m.tendon_frictionloss, d.cfrc_ext.ravel(),
            tables.program, tables.law_constants, tables.log,
        )  # fmt: skip

    return step


_BUSY_TEXT = (
    "another simulation is running in this process (MuJoCo's control callback is "
    "process-global): run one simulation per process (a Dask worker needs --nthreads 1)"
)


def busy() -> bool:
    """Whether a simulation of this process holds the control callback now."""
    return _BUSY.locked()


def refuse_if_busy() -> None:
    """Raise SimulationBusy while a simulation of this process runs: compiling a model then
    would call its callback (a Python one fails on a foreign MjData)."""
    if _BUSY.locked():
        raise SimulationBusy(_BUSY_TEXT)


@contextlib.contextmanager
def installed(
    tables: ElementTables, callback: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None
) -> Iterator[None]:
    """The element step installed as MuJoCo's control callback for the ``with`` body:
    natively (``callback`` None) or the given Python binding.

    Refuses (:class:`~washsim3d.errors.SimulationBusy`) while another simulation of this
    process holds it, or while a foreign control callback is installed (it would be
    silently replaced); on exit the previous callback and an empty table are restored.
    """
    if not _BUSY.acquire(blocking=False):
        raise SimulationBusy(_BUSY_TEXT)
    try:
        previous = mujoco.get_mjcb_control()
        if previous is not None:
            raise SimulationBusy(
                f"a control callback is already installed in this process ({previous!r}); "
                "remove it (mujoco.set_mjcb_control(None)) before running a simulation"
            )
        tables.state[State.time] = tables.data.time
        if callback is None:
            _TABLE[0] = tables.slots.ctypes.data
            mujoco.set_mjcb_control(native_callback())
        else:
            mujoco.set_mjcb_control(callback)
        try:
            yield
        finally:
            mujoco.set_mjcb_control(previous)
            _TABLE[0] = 0
    finally:
        _BUSY.release()
