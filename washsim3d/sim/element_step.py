"""The one element step: controller, drive, dampers and load cells, once per physics step.

MuJoCo calls its control callback once a physics step; everything the model does not do
natively happens here, in this order:

1. the controller, every ``ctrl_every`` steps (its command is held in between): a compiled
   law (``law`` >= 0, :func:`_law`; repetitive control's delay line lies in its constants
   array), or a command written into ``state`` beforehand by a Python-only controller
   (``law`` = ``EXTERNAL_LAW``, e.g. a subclass that changes a law);
2. the drive: program reference, PI speed control and motor electrics (drive.drive_step);
3. the two dampers: Spencer MR (state y, z, u; RK4 sub-steps), Bingham (writes the
   model's tendon friction and damping), or native viscous/friction (only the active force);
4. the load cells the next control step reads, and the optional control log;
5. the bumpers: each pad's contact force on its wall (its Kelvin-Voigt law, k delta +
   c delta', delta its compression, is the contact's: washsim3d.machine.bumpers), plus its
   solid stop's once the pad is compressed to its thickness (both contact sensors: the
   previous step's values); its peak, impulse and deepest compression since the recorder
   last read (and cleared) them;
6. the tub's peak amplitude hypot(y, z) since the recorder last read (and cleared) it;
7. the forces into the cabinet at every step (:func:`_track_forces`): the peaks of the
   dynamic vertical and the horizontal suspension force, of the floor friction and of each
   foot's normal force, and the
   sums a least-squares fit of their 1x (drum angle) components needs, since the recorder
   last read (and cleared) them, so maxima and 1x amplitudes do not depend on the sample rate.

:func:`element_step` is a plain function marked ``register_jitable``: the Python reference
callback (``callbacks.python_callback``) runs it interpreted on numpy views of MjData, the
native callback (``callbacks``) compiled on the same arrays through raw pointers. So the
sequence exists once, and tests/sim/test_callbacks.py checks the compilation, not two copies.

Layout: ``slots`` (int64: addresses, indices, sizes, counters) and ``state`` (float64:
element states, constants and outputs), both named by IntEnums (numba reads the members
as compile-time constants).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba.extending import register_jitable

from washsim3d.control import controllers as ctl
from washsim3d.inputs.programs import reference_from_table
from washsim3d.machine import names
from washsim3d.machine.dampers import _force, _rk4, _substeps
from washsim3d.machine.drive import drive_step

Slot = IntEnum(
    "Slot",
    [
        "data",  # the MjData this callback serves (others are left alone)
        *("qpos", "qvel", "ctrl", "ten_length", "ten_velocity", "sensordata"),  # MjData arrays
        *("tendon_damping", "tendon_frictionloss"),  # MjModel arrays (Bingham writes them)
        *("nq", "nv", "nu", "ntendon", "nsensordata"),  # their sizes
        *("state", "program", "n_program", "law_constants", "n_law_constants"),  # our arrays
        *("motor", "drum_v", "slide_zq", "slide_zv", "cabinet_vz", "accel_z"),  # indices, -1: none
        *("tendon0", "tendon1", "actuator0", "actuator1"),
        *("damper_kind", "law", "ctrl_every", "steps", "has_drive"),
        *("ctrl_log", "ctrl_log_rows"),  # optional: the controls of every step, for replays
        "n_bumpers",
        "bumper_pads",  # sensordata of the pads' contacts, (force (3,), depth) each; -1: none
        "bumper_stops",  # sensordata of the solid stops' contact forces, (3,) each; -1: none
        "slide_yq",  # qpos of the tub's y slide (-1: none), for the amplitude's peak
        *("cfrc_ext", "nbody", "tub_body"),  # MjData.cfrc_ext (nbody, 6), the tub's row (-1: none)
        *("drum_q", "feet"),  # qpos of the drum angle; sensordata of the 4 foot sensors (-1: none)
    ],
    start=0,
)
"""int64 slots: addresses, sizes, indices and counters."""

MR_FIELDS = ("home", "y", "z", "u", "force")
"""One Spencer damper's block of ``State``: home length, Bouc-Wen states, applied force."""

BUMPER_FIELDS = ("bumper_peak", "bumper_impulse", "bumper_deflection")
"""One bumper's block of ``State``: since the last read its peak force (N), impulse (N s)
and deepest compression (m)."""
MAX_BUMPERS = len(names.BUMPERS)

HARMONIC_BASIS = ("n", "sin", "cos", "sin_sin", "sin_cos")
"""The sums over an interval's steps of 1, sin(theta), cos(theta), sin^2 and sin cos (theta:
the drum angle): with TRACKED_FORCES' sums of f, f sin and f cos, a least-squares fit of
f = a sin + b cos + c over any run of intervals (metrics.harmonic_windows)."""
TRACKED_FORCES = ("fx", "fy", "fz", "floor_x", "floor_y")
"""The forces whose 1x sums the step keeps: the suspension's on the cabinet (world x, y, z)
and the floor's friction on the feet (x, y), N."""

State = IntEnum(
    "State",
    [
        *("time", "dt", "volts", "active_force", "active_per_damper", "lean", "gravity"),
        *("last_force0", "last_force1", "law_filter"),  # load cells; controller filter state
        *("current", "integral", "voltage", "r", "ell", "k_m", "k_t", "i_max", "kp", "ki"),  # drive
        *(f"{name}0" for name in MR_FIELDS),  # MR damper 0
        *(f"{name}1" for name in MR_FIELDS),  # MR damper 1
        *("static", "k1", "x0", "c0a", "c0b", "k0", "c1a", "c1b", "alpha_a", "alpha_b"),
        *("gamma", "beta", "a", "n", "eta", "sub_rate", "sub_z", "sub_rest"),
        *("fc_a", "fc_b", "c0_a", "c0_b", "f0", "b_eta", "bingham_u0", "bingham_u1"),  # Bingham
        *(f"{name}{i}" for i in range(MAX_BUMPERS) for name in BUMPER_FIELDS),  # bumpers
        "peak_amplitude",  # the tub's largest hypot(y, z) since the recorder last read it, m
        *("f_z0", "track_angle"),  # the suspension's F_z at t = 0 (N); the drum angle it pairs with
        *("peak_f_ver", "peak_f_hor", "peak_floor"),  # force peaks since the last read, N
        *(f"peak_normal{i}" for i in range(4)),  # each foot's largest normal force (names.FEET), N
        *(f"h_{name}" for name in HARMONIC_BASIS),  # sums of the 1x fit's basis products
        *(f"h_{force}_{b}" for force in TRACKED_FORCES for b in ("1", "sin", "cos")),  # N
    ],
    start=0,
)
"""float64 state: element states, constants and outputs."""

SPENCER_COEFFICIENTS = (
    *("c0a", "c0b", "k0", "c1a", "c1b", "alpha_a", "alpha_b", "gamma", "beta", "a", "n", "eta"),
)
"""The order of ``SpencerParams.kernel_args()``, as it lies in ``State``."""

KIND_NATIVE, KIND_MR, KIND_BINGHAM = 0, 1, 2
NO_LAW = -1  # no controller: no control step, no load cells
EXTERNAL_LAW = -2  # a Python controller writes volts and force into state before the step
N_SLOTS, N_STATE = len(Slot), len(State)
MR_STRIDE = State.home1 - State.home0
BUMPER_STRIDE = len(BUMPER_FIELDS)

# the arithmetic below reads these blocks by offset: the layout must be what it says
assert [State[f"{f}{i}"] for i in range(2) for f in MR_FIELDS] == list(
    range(State.home0, State.home0 + 2 * MR_STRIDE)
)
assert MR_STRIDE == len(MR_FIELDS)
assert [State[f"peak_normal{i}"] for i in range(4)] == list(range(State.peak_normal0, State.peak_normal0 + 4))
assert [State[f"h_{f}_{b}"] for f in TRACKED_FORCES for b in ("1", "sin", "cos")] == list(
    range(State.h_fx_1, State.h_fx_1 + 3 * len(TRACKED_FORCES))
)
assert [State[k] for k in SPENCER_COEFFICIENTS] == list(range(State.c0a, State.c0a + 12))
assert State.last_force1 == State.last_force0 + 1 and State.bingham_u1 == State.bingham_u0 + 1
assert [State[f"{f}{i}"] for i in range(MAX_BUMPERS) for f in BUMPER_FIELDS] == list(
    range(State.bumper_peak0, State.bumper_peak0 + MAX_BUMPERS * BUMPER_STRIDE)
)


@register_jitable
def _law(code, k, filt, drum_speed, accel, x, v, cabinet_v, damper_force):  # noqa: ANN001, ANN202
    """(volts, force, filter state) of controller law ``code`` with constants ``k`` (repetitive
    control also keeps its memory there: controllers.REP_*)."""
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
    if code == ctl.LAW_SKY_GROUND_HYBRID:
        return ctl.sky_ground_hybrid(v, cabinet_v, k), 0.0, filt
    if code == ctl.LAW_LYAPUNOV:
        return ctl.lyapunov(x, v, damper_force, k[0], k[1]), 0.0, filt
    if code == ctl.LAW_BANG_BANG:
        return ctl.bang_bang(x, v, damper_force, k[0]), 0.0, filt
    if code == ctl.LAW_CLIPPED_OPTIMAL:
        return ctl.clipped_optimal(x, v, damper_force, k[0], k[1]), 0.0, filt
    if code == ctl.LAW_ACCELERATION_FEEDBACK:
        filt, force = ctl.acceleration_feedback(accel, filt, k[0], k[1], k[2])
        return 0.0, ctl.shaped_force(force, drum_speed, k), filt
    if code == ctl.LAW_REPETITIVE:  # its delay line lies in k after its constants
        filt, force = ctl.repetitive(accel, filt, drum_speed, x, v, k)
        return 0.0, force, filt
    return 0.0, 0.0, filt  # passive


@register_jitable
def _at(values, index):  # noqa: ANN001, ANN202
    """values[index], or 0 where the model lacks that coordinate (index -1)."""
    return values[index] if index >= 0 else 0.0


@register_jitable
def _track_forces(c, s, qpos, sensordata, cfrc_ext):  # noqa: ANN001, ANN202
    """Step 7: peaks and 1x sums of the forces into the cabinet.

    MuJoCo's cfrc_ext of the tub holds, in its force part, the sum of the tendon forces on
    it (springs, dampers, bellows, their friction and actuators): the suspension's force on
    the cabinet is its negative. Like the foot sensors it is the previous step's (this call
    runs inside mj_forward, before the stage that computes them), so it pairs with the
    drum angle this function kept at that step.
    """
    row = c[Slot.tub_body] * 6
    fx, fy, fz = -cfrc_ext[row + 3], -cfrc_ext[row + 4], -cfrc_ext[row + 5]
    s[State.peak_f_ver] = max(s[State.peak_f_ver], abs(fz - s[State.f_z0]))
    s[State.peak_f_hor] = max(s[State.peak_f_hor], math.hypot(fx, fy))
    floor_x, floor_y = 0.0, 0.0
    feet = c[Slot.feet]
    if feet >= 0:  # the floor's force on each foot is the sensor's negative (physics.foot_forces)
        for i in range(4):
            floor_x -= sensordata[feet + 4 * i + 1]
            floor_y -= sensordata[feet + 4 * i + 2]
            s[State.peak_normal0 + i] = max(s[State.peak_normal0 + i], -sensordata[feet + 4 * i + 3])
        s[State.peak_floor] = max(s[State.peak_floor], math.hypot(floor_x, floor_y))
    if c[Slot.drum_q] < 0:
        return
    angle = s[State.track_angle]
    s[State.track_angle] = qpos[c[Slot.drum_q]]
    sin, cos = math.sin(angle), math.cos(angle)
    s[State.h_n] += 1.0
    s[State.h_sin] += sin
    s[State.h_cos] += cos
    s[State.h_sin_sin] += sin * sin
    s[State.h_sin_cos] += sin * cos
    base = State.h_fx_1
    for j, f in enumerate((fx, fy, fz, floor_x, floor_y)):
        s[base + 3 * j] += f
        s[base + 3 * j + 1] += f * sin
        s[base + 3 * j + 2] += f * cos


@register_jitable
def element_step(  # noqa: ANN201
    c,  # noqa: ANN001  slots (int64, N_SLOTS)
    s,  # noqa: ANN001  state (float64, N_STATE)
    qpos, qvel, ctrl, ten_length, ten_velocity, sensordata,  # noqa: ANN001  MjData arrays
    damping, frictionloss,  # noqa: ANN001  MjModel tendon arrays
    cfrc_ext,  # noqa: ANN001  MjData.cfrc_ext, flat (nbody * 6)
    program,  # noqa: ANN001  (n_program, 8) program table
    k,  # noqa: ANN001  law constants
    log,  # noqa: ANN001  (ctrl_log_rows, nu) control log, or empty
):  # fmt: skip
    """One control-callback call (see the module docstring for the order)."""
    dt = s[State.dt]
    law = c[Slot.law]
    if law >= 0 and c[Slot.steps] % c[Slot.ctrl_every] == 0:
        volts, force, filtered = _law(
            law,
            k,
            s[State.law_filter],
            _at(qvel, c[Slot.drum_v]),
            sensordata[c[Slot.accel_z]] - s[State.gravity],
            _at(qpos, c[Slot.slide_zq]),
            _at(qvel, c[Slot.slide_zv]),
            _at(qvel, c[Slot.cabinet_vz]),
            (s[State.last_force0] + s[State.last_force1]) * s[State.lean],
        )
        s[State.law_filter] = filtered
        s[State.volts] = min(max(volts, 0.0), ctl.V_MAX)
        s[State.active_force] = force
        s[State.active_per_damper] = force / (2.0 * s[State.lean])  # pushes the tub up along both
    c[Slot.steps] += 1

    if c[Slot.has_drive]:
        current, integral, voltage, torque = drive_step(
            s[State.current],
            s[State.integral],
            _at(qvel, c[Slot.drum_v]),
            reference_from_table(program, s[State.time]),
            dt,
            s[State.r], s[State.ell], s[State.k_m], s[State.k_t], s[State.i_max], s[State.kp], s[State.ki],
        )  # fmt: skip
        s[State.current], s[State.integral], s[State.voltage] = current, integral, voltage
        ctrl[c[Slot.motor]] = torque

    volts = s[State.volts]
    kind = c[Slot.damper_kind]
    for i in range(2):
        tendon = c[Slot.tendon0 + i]
        actuator = c[Slot.actuator0 + i]
        if kind == KIND_MR:
            base = State.home0 + MR_STRIDE * i  # home, y, z, u, force of damper i
            x = ten_length[tendon] - s[base]
            v = ten_velocity[tendon]
            y, z, u = s[base + 1], s[base + 2], s[base + 3]
            args = (
                s[State.c0a], s[State.c0b], s[State.k0], s[State.c1a], s[State.c1b], s[State.alpha_a],
                s[State.alpha_b], s[State.gamma], s[State.beta], s[State.a], s[State.n], s[State.eta],
            )  # fmt: skip
            # relative to the accumulator's static force k1 (0 - x0), which the springs carry
            force = _force(y, z, u, x, v, s[State.k1], s[State.x0], *args) - s[State.static]
            s[base + 4] = force
            ctrl[actuator] = -force  # resists extension
            substeps = _substeps(s[State.sub_rate], s[State.sub_z], s[State.sub_rest], dt, v)
            y, z, u = _rk4(y, z, u, x, v, volts, dt, substeps, *args)
            s[base + 1], s[base + 2], s[base + 3] = y, z, u
        elif kind == KIND_BINGHAM:
            u = s[State.bingham_u0 + i]
            frictionloss[tendon] = s[State.fc_a] + s[State.fc_b] * u
            damping[tendon] = s[State.c0_a] + s[State.c0_b] * u
            ctrl[actuator] = -s[State.f0] + s[State.active_per_damper]
            s[State.bingham_u0 + i] = volts + (u - volts) * math.exp(-s[State.b_eta] * dt)
        else:
            ctrl[actuator] = s[State.active_per_damper]

    if law != NO_LAW:  # the load cells the next control step reads: the dampers' own resistance
        for i in range(2):
            tendon = c[Slot.tendon0 + i]
            passive = damping[tendon] * ten_velocity[tendon]
            if kind == KIND_MR:
                passive += s[State.force0 + MR_STRIDE * i]
            s[State.last_force0 + i] = passive
    pads, stops = c[Slot.bumper_pads], c[Slot.bumper_stops]
    for i in range(c[Slot.n_bumpers]):  # each pad's and its stop's contact force (the sensors)
        base = State.bumper_peak0 + BUMPER_STRIDE * i
        a = pads + 4 * i  # force (3,) in the contact frame, then the depth (dist < 0: in)
        force = math.sqrt(sensordata[a] ** 2 + sensordata[a + 1] ** 2 + sensordata[a + 2] ** 2)
        compression = -sensordata[a + 3]
        if stops >= 0:  # the solid stop's share
            a = stops + 3 * i
            force += math.sqrt(sensordata[a] ** 2 + sensordata[a + 1] ** 2 + sensordata[a + 2] ** 2)
        s[base] = max(s[base], force)
        s[base + 1] += force * dt
        s[base + 2] = max(s[base + 2], compression)
    # the tub's amplitude at every step, so its maximum does not depend on the sample rate
    amplitude = math.hypot(_at(qpos, c[Slot.slide_yq]), _at(qpos, c[Slot.slide_zq]))
    s[State.peak_amplitude] = max(s[State.peak_amplitude], amplitude)
    if c[Slot.tub_body] >= 0:
        _track_forces(c, s, qpos, sensordata, cfrc_ext)
    if c[Slot.ctrl_log_rows] > 0 and c[Slot.steps] <= c[Slot.ctrl_log_rows]:
        for j in range(c[Slot.nu]):
            log[c[Slot.steps] - 1, j] = ctrl[j]
    s[State.time] += dt  # as mj_step advances d->time after the callback


def empty_log(nu: int) -> np.ndarray:
    """A control log with no rows (no logging)."""
    return np.zeros((0, nu))
