"""Component rigs: the bumpers (the tub launched at a wall, a static push on a pad) and
the dampers (a sinusoidal stroke, :func:`damper_loop`).

The tub alone (suspension, gravity and cabinet motion switched off) in the real model,
with the element step installed as in a run, so the forces measured are those a run
records. Three rigs, each returning a dict (``table`` formats one):

Over 500 lines because it is one concern, the component rigs, each rig beside the closed
form it is checked against.

- :func:`bumper_impact`: the tub, kept to the one slide normal to ``wall``, launched at it
  at ``speed_m_s`` from touching. Every pad facing that wall strikes at once, so the rig's
  mass per pad is M / n, the mass the pads' damping was set for (params.BumperParams):
  the restitution is the stated one. References: the impulse m_eff v0 (1 + e), with m_eff
  the tub (its pads ride on it); the bumper law for the peak force v0 sqrt(n k m_eff)
  (e = 1 limit, an upper bound).
- :func:`bumper_static`: the tub, kept to its vertical slide, pushed up on the n pads of the
  top counterweight with n ``force_n`` until it rests: each pad deflects F / k.
- :func:`damper_loop`: the machine's own damper (tendon ``frictionloss`` and ``damping`` for
  viscous and friction, the compiled element step for mr and bingham) under a prescribed
  sinusoidal stroke along its axis; the energy per cycle of the steady loop beside
  4 F_c X + pi c omega X^2 (thesis eq. 2.1 under x = X sin omega t).

And two rigs of the rubber feet (params.CabinetParams), on the whole machine with the tub
welded to the cabinet (its own weight on its feet, as it stands), pushed at the centre of
the feet's rectangle so that it sinks without tilting:

- :func:`foot_static`: a static push of 4 ``force_n``: each foot's stiffness is the push per
  foot over the sink, against cabinet.foot_stiffness (spring and contact in series).
- :func:`foot_dynamic`: a vertical force 4 F0 sin(omega t) at cabinet.foot_loss_freq_hz, the
  steady loop of each foot's floor force against its mount's height: the loss factor
  eta = E / (pi k X^2) (E the energy per cycle, X the amplitude), against
  cabinet.foot_loss_factor (the damper c = eta k / omega has exactly this loss at omega).

Over 500 lines because it holds five rigs of one kind (a component of the real model driven
through :meth:`Simulation.stepper` and measured against its law); each is short.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import names
from washsim3d.machine.dampers import BinghamParams, bushed_friction_loop_energy, check_voltage
from washsim3d.machine.geometry import WALL_NORMALS, bumper_free_clearance
from washsim3d.machine.geometry import foot_positions as _points_on_cabinet
from washsim3d.machine.model import Constraints, build_model
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.machine.params import DAMPER_KINDS, MachineParams
from washsim3d.machine.physics import Washer
from washsim3d.sim.element_step import BUMPER_STRIDE, State
from washsim3d.sim.simulation import Simulation

TOUCH_M = 1e-4
"""m: the rig starts the pads this far from their wall (contact begins within a step)."""
MAX_SPEED_M_S = 5.0
"""m/s: the fastest launch the rig takes (a tub strike is well under 1 m/s)."""
MAX_FORCE_N = 1e4
"""N: the largest static push per pad (beyond it the pad is solid at any stiffness in range)."""
MIN_SPEED_M_S = 0.01
"""m/s: the slowest launch with a meaning: slower, the pad's deflection and the rebound are
below the solver's resolution (1e-300 m/s gave a restitution of -1)."""
MIN_FORCE_N = 1.0
"""N: the smallest static push with a meaning: smaller, the deflection is below the solver's
resolution (1e-300 N gave a foot stiffness of 3.9e12 N/m against 5e5 specified)."""


def _tub_alone(params: MachineParams, axis: int) -> tuple[Simulation, list[str]]:
    """The tub on the one slide along ``axis``, cabinet fixed, no gravity and no suspension
    forces (so that only the pads act on it), with its element step ready."""
    params = replace(params, physics=replace(params.physics, gravity=0.0))
    dof = ("x", "y", "z")[axis]
    sim = Simulation(params, constraints=Constraints(cabinet_fixed=True, tub_dofs=(dof,)), hold_rpm=0.0)
    m = sim.model
    for attr in ("tendon_stiffness", "tendon_damping", "tendon_stiffnesspoly", "tendon_dampingpoly"):
        getattr(m, attr)[:] = 0.0
    return sim, [dof]


def _bumper_ids(wall: str) -> list[int]:
    return [i for i, b in enumerate(names.BUMPERS) if names.bumper_wall(b) == wall]


def _impulses(sim: Simulation, ids: list[int]) -> float:
    s = sim.tables.state
    return float(sum(s[State.bumper_impulse0 + BUMPER_STRIDE * i] for i in ids))


def _penetration(model: mujoco.MjModel, data: mujoco.MjData, pads: set[int]) -> float:
    """Deepest contact penetration of a pad into a wall now, m (0: none)."""
    deepest = 0.0
    for k in range(data.ncon):
        contact = data.contact[k]
        if contact.geom1 in pads or contact.geom2 in pads:
            deepest = max(deepest, -float(contact.dist))
    return deepest


def bumper_impact(
    params: MachineParams | None = None,
    *,
    speed_m_s: float = 0.3,
    wall: str = "cabinet_back",
    duration_s: float = 0.1,
) -> dict[str, Any]:
    """The tub launched squarely at ``wall`` at ``speed_m_s`` (m/s) from touching: measured
    restitution, impulse (N s), peak force (N) and penetration (m), beside the references."""
    params = params or thesis_2002()
    if not speed_m_s > 0:
        raise InputError("--speed-m-s", speed_m_s, "a speed > 0 m/s")
    if wall not in names.WALLS:
        raise InputError("--wall", wall, "one of " + ", ".join(names.WALLS))
    axis, sign = WALL_NORMALS[wall]
    sim, _ = _tub_alone(params, axis)
    m, d = sim.model, sim.washer.data
    ids = _bumper_ids(wall)
    gap = min(bumper_free_clearance(params)[names.BUMPERS[i]] for i in ids)
    slide = m.joint(names.TUB_SLIDES[axis])
    d.qpos[slide.qposadr[0]] = -sign * (gap - TOUCH_M)
    d.qvel[slide.dofadr[0]] = -sign * speed_m_s
    mujoco.mj_forward(m, d)
    pads = {m.geom(names.bumper_pad(names.BUMPERS[i])).id for i in ids}
    m_eff = float(m.body_subtreemass[m.body(names.TUB).id])  # the pads ride on the tub
    dt = m.opt.timestep
    peak = penetration = 0.0
    with sim.stepper():
        previous = 0.0
        for _ in range(int(round(duration_s / dt))):
            mujoco.mj_step(m, d)
            impulse = _impulses(sim, ids)
            peak = max(peak, (impulse - previous) / dt)
            previous = impulse
            penetration = max(penetration, _penetration(m, d, pads))
    v_out = sign * float(d.qvel[slide.dofadr[0]])
    e_spec = params.bumpers.restitution
    k_total = len(ids) * params.bumpers.stiffness
    return {
        "wall": wall,
        "bumpers": len(ids),
        "timestep_s": dt,
        "speed_m_s": speed_m_s,
        "restitution": v_out / speed_m_s,
        "restitution_specified": e_spec,
        "m_eff_kg": m_eff,
        "impulse_ns": _impulses(sim, ids),
        "impulse_expected_ns": m_eff * speed_m_s * (1.0 + e_spec),
        "momentum_change_ns": m_eff * (speed_m_s + v_out),
        "peak_force_n": peak,
        "peak_force_bound_n": speed_m_s * math.sqrt(k_total * m_eff),
        "penetration_m": penetration,
        "deflection_m": float(
            max(sim.tables.state[State.bumper_deflection0 + BUMPER_STRIDE * i] for i in ids)
        ),
    }


def bumper_static(
    params: MachineParams | None = None, *, force_n: float = 500.0, settle_s: float = 1.0
) -> dict[str, Any]:
    """The tub pushed up with n ``force_n`` (N) on the n top bumpers until it rests: each
    pad's compression (the least and the most) and the tub's travel past touching, beside
    F / k (m)."""
    params = params or thesis_2002()
    if not force_n > 0:
        raise InputError("--force-n", force_n, "a push > 0 N")
    wall = "cabinet_top"
    axis, sign = WALL_NORMALS[wall]
    sim, _ = _tub_alone(params, axis)
    m, d = sim.model, sim.washer.data
    bumpers = [names.BUMPERS[i] for i in _bumper_ids(wall)]
    gap = min(bumper_free_clearance(params)[b] for b in bumpers)
    slide = m.joint(names.TUB_SLIDES[axis])
    d.qpos[slide.qposadr[0]] = gap
    d.xfrc_applied[m.body(names.TUB).id, axis] = -sign * force_n * len(bumpers)
    mujoco.mj_forward(m, d)
    with sim.stepper():
        mujoco.mj_step(m, d, int(round(settle_s / m.opt.timestep)))
    # each pad's compression: its contact's depth (the pad sensor's dist, < 0 inside)
    depth = [-float(d.sensor(names.bumper_pad_force(b)).data[3]) for b in bumpers]
    expected = force_n / params.bumpers.stiffness
    return {
        "force_n": force_n,
        "stiffness_n_m": params.bumpers.stiffness,
        "deflection_expected_m": expected,
        "bumpers": len(bumpers),
        "deflection_m": min(depth),
        "deflection_max_m": max(depth),
        "travel_m": float(d.qpos[slide.qposadr[0]]) - gap,
        "velocity_m_s": float(d.qvel[slide.dofadr[0]]),
    }


DAMPER_FREQ_HZ = (0.1, 20.0)
"""Hz: the damper rig's stroke frequencies (a washer damper sees 0.5-25 Hz; 100+ steps a cycle)."""
DAMPER_MAX_AMPLITUDE_M = 0.05
"""m: the largest damper stroke amplitude (a washer damper's stroke is a few cm)."""


def _damper_axis(model: mujoco.MjModel, data: mujoco.MjData, tendon: int) -> np.ndarray:
    """Unit vector (world) from the damper's cabinet anchor to its tub anchor, at the live pose:
    moving the tub along it by s extends the straight two-site tendon by exactly s."""
    adr, num = int(model.tendon_adr[tendon]), int(model.tendon_num[tendon])
    ends = [int(model.wrap_objid[adr]), int(model.wrap_objid[adr + num - 1])]
    tub = model.body(names.TUB).id
    on_tub = _descends(model, int(model.site_bodyid[ends[0]]), tub)
    tub_end, cab_end = (ends[0], ends[1]) if on_tub else (ends[1], ends[0])
    axis = data.site_xpos[tub_end] - data.site_xpos[cab_end]
    return axis / np.linalg.norm(axis)


def _descends(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return body == ancestor


def damper_loop(
    params: MachineParams | None = None,
    *,
    kind: str,
    amplitude_m: float,
    freq_hz: float,
    volts: float = 0.0,
    cycles: int = 3,
) -> dict[str, Any]:
    """One damper of the 3D machine (``names.DAMPERS[0]``, law ``kind``) under the stroke
    x = X sin(2 pi f t) along its axis (``amplitude_m`` X in m, ``freq_hz`` f in Hz; MR and
    Bingham at the constant command ``volts``, V).

    The tub (cabinet fixed, gravity, contacts and every other element's stiffness and
    damping off) is moved along the damper's axis by setting its slides each physics step,
    so the damper's stroke is exactly x(t); MuJoCo then computes the damper force as in a
    run (the friction row of ``efc_force`` for frictionloss, tendon damping, the element
    step's actuators). The physics step is shortened to divide the period (at most
    ``physics.timestep``). Over the last of ``cycles`` cycles: ``energy_j`` = the loop's
    area, the integral of F dx (J); ``f_max_n`` / ``f_min_n`` (N, positive resists
    extension); the law's own ``friction_n`` (F_c) and ``damping_ns_per_m`` (c) and, for
    viscous, friction and bingham, ``energy_expected_j`` = 4 F_c X + pi c omega X^2 (mr: None,
    the Spencer model has no single Coulomb level or viscous coefficient; compare its loop
    with ``washsim3d mr-loop --mr-model`` of ``suspension.damper_mr_set``). A machine whose
    dampers sit on rubber bushes (``suspension.damper_bush_stiffness`` > 0) is stroked through
    them: ``energy_j`` is the chain's loop (F against the chain's stroke x), and for viscous and
    friction ``energy_expected_j`` the series law's (:func:`dampers.bushed_friction_loop_energy`),
    ``energy_without_bushes_j`` the rigid damper's beside it and ``bush_series_stiffness_n_per_m``
    the bushes' k/2 (None without bushes).
    """
    params = params or thesis_2002()
    if kind not in DAMPER_KINDS:
        raise InputError("--damper", kind, "one of " + ", ".join(DAMPER_KINDS))
    if not (DAMPER_FREQ_HZ[0] <= freq_hz <= DAMPER_FREQ_HZ[1]):
        low, high = DAMPER_FREQ_HZ
        raise InputError("--freq-hz", freq_hz, f"a frequency from {low:g} to {high:g} Hz")
    if not (0.0 < amplitude_m <= DAMPER_MAX_AMPLITUDE_M):
        allowed = f"an amplitude > 0 m, at most {DAMPER_MAX_AMPLITUDE_M:g} m"
        raise InputError("--amplitude-m", amplitude_m, allowed)
    check_voltage(volts, field="--volts")
    per_cycle = math.ceil(1.0 / (freq_hz * params.physics.timestep))
    dt = 1.0 / (freq_hz * per_cycle)
    params = replace(
        params,
        suspension=replace(params.suspension, damper_kind=kind),
        physics=replace(params.physics, gravity=0.0, timestep=dt),
    )
    bingham = BinghamParams()
    sim = Simulation(
        params,
        constraints=Constraints(cabinet_fixed=True, tub_dofs=("x", "y", "z"), contacts=False),
        hold_rpm=0.0,
        volts=volts,
        bingham=bingham,
        check_walls=False,
    )
    m, d = sim.model, sim.washer.data
    tendon = m.tendon(names.DAMPERS[0]).id
    law_damping = float(m.tendon_damping[tendon])
    law_friction = float(m.tendon_frictionloss[tendon])
    for t in range(m.ntendon):  # only the damper under test acts (its twin strokes otherwise)
        if t != tendon and kind in ("viscous", "friction"):
            m.tendon_frictionloss[t] = 0.0
        if t != tendon:
            m.tendon_damping[t] = 0.0
    for attr in ("tendon_stiffness", "tendon_stiffnesspoly", "tendon_dampingpoly"):
        getattr(m, attr)[:] = 0.0
    bushed = params.suspension.bushes_built
    free = params.suspension.damper_free_stroke if params.suspension.free_stroke_built else 0.0
    chained = bushed or free > 0  # the damper behind a mount chain (bushes, free stroke)
    mujoco.mj_forward(m, d)
    axis = _damper_axis(m, d, tendon)
    slides = [m.joint(j) for j in names.TUB_SLIDES]
    qadr = np.array([int(j.qposadr[0]) for j in slides])
    vadr = np.array([int(j.dofadr[0]) for j in slides])
    home = d.qpos[qadr].copy()
    omega = 2.0 * math.pi * freq_hz
    n = cycles * per_cycle
    force = np.empty(n)
    rate = np.empty(n)
    with sim.stepper():
        for k in range(n):
            t = k * dt
            d.qpos[qadr] = home + amplitude_m * math.sin(omega * t) * axis
            d.qvel[vadr] = amplitude_m * omega * math.cos(omega * t) * axis
            mujoco.mj_step(m, d)  # forces from the state set above; its integration is discarded
            force[k] = -sim.washer.tendon_forces()[_damper_index()]  # resisting extension: > 0
            # with bushes or a free stroke the chain (mounts + damper) is stroked: its rate is
            # x', the damper's own stroke being x less the bushes' deflection and the sleeve's play
            rate[k] = amplitude_m * omega * math.cos(omega * t) if chained else float(d.ten_velocity[tendon])
    last = slice(n - per_cycle, n)
    energy = float(np.sum(force[last] * rate[last]) * dt)  # periodic: the rectangle rule is spectral
    if kind == "bingham":
        law_friction, law_damping = bingham.coulomb(volts), bingham.viscous(volts)
    result: dict[str, Any] = {
        "kind": kind,
        "amplitude_m": amplitude_m,
        "freq_hz": freq_hz,
        "volts": volts,
        "timestep_s": dt,
        "energy_j": energy,
        "f_max_n": float(force[last].max()),
        "f_min_n": float(force[last].min()),
        "friction_n": law_friction if kind != "mr" else None,
        "damping_ns_per_m": law_damping if kind != "mr" else None,
    }
    if kind != "mr":
        rigid = free_stroke_loop_energy(
            amplitude_m=amplitude_m,
            omega=omega,
            friction=result["friction_n"],
            damping=result["damping_ns_per_m"],
            free_stroke=free,
        )
        result["energy_without_bushes_j"] = rigid
        result["energy_expected_j"] = rigid
    result["free_stroke_m"] = free
    s = params.suspension
    result["bush_series_stiffness_n_per_m"] = s.bush_series_stiffness if bushed else None
    if bushed and free > 0:  # no closed form for bushes and a free stroke in series
        result["energy_expected_j"] = None
    elif bushed and kind in ("viscous", "friction"):
        # the series law: the damper (F_c, c) behind the bushes' k/2, c/2 (dampers.py)
        result["energy_expected_j"] = bushed_friction_loop_energy(
            amplitude_m=amplitude_m,
            freq_hz=freq_hz,
            friction=result["friction_n"],
            damping=result["damping_ns_per_m"],
            bush_stiffness=s.bush_series_stiffness,
            bush_damping=s.bush_series_damping,
        )
    return result


def free_stroke_loop_energy(
    *, amplitude_m: float, omega: float, friction: float, damping: float, free_stroke: float
) -> float:
    """Energy per cycle (J) of a rigidly mounted friction damper (F_c, c) behind a free stroke
    s under x = X sin(omega t): from each reversal the sleeve travels 2 s with the rod (no
    force), then the damper slides, from sin(theta_1) = -1 + 2 s / X to the next reversal:
    4 F_c (X - s) + c omega X^2 (pi/2 - theta_1 - sin(2 theta_1) / 2); at s = 0 the
    describing function's 4 F_c X + pi c omega X^2, below X = s nothing."""
    if amplitude_m <= free_stroke:
        return 0.0
    theta = math.asin(-1.0 + 2.0 * free_stroke / amplitude_m)
    viscous = damping * omega * amplitude_m**2 * (math.pi / 2.0 - theta - math.sin(2.0 * theta) / 2.0)
    return 4.0 * friction * (amplitude_m - free_stroke) + viscous


def _damper_index() -> int:
    """Index of names.DAMPERS[0] in Washer.tendon_forces (SPRINGS, DAMPERS, BELLOWS order)."""
    return len(names.SPRINGS)


def _machine_on_its_feet(params: MachineParams) -> tuple[Washer, np.ndarray]:
    """The machine at home with its tub welded to the cabinet, and the feet's mounts: where
    each foot meets the cabinet (a rubber pad's body, a contact foot's sphere centre), (4, 3)
    m cabinet frame."""
    washer = Washer(build_model(params, constraints=Constraints(tub_dofs=())))
    washer.reset_home()
    return washer, washer.foot_offsets()


def _push(washer: Washer, force_n: float) -> None:
    """A vertical force on the cabinet at its origin (the centre of the feet), N (> 0 down)."""
    m, d = washer.model, washer.data
    d.qfrc_applied[:] = 0.0
    mujoco.mj_applyFT(
        m,
        d,
        np.array([0.0, 0.0, -force_n]),
        np.zeros(3),
        d.xpos[washer.cabinet_body].copy(),
        washer.cabinet_body,
        d.qfrc_applied,
    )


def _mount_heights(washer: Washer, mounts: np.ndarray) -> np.ndarray:
    """World height of each foot's mount on the cabinet (where its spring meets it), (4,) m."""
    d = washer.data
    pos, quat = d.xpos[washer.cabinet_body][None], d.xquat[washer.cabinet_body][None]
    return _points_on_cabinet(pos, quat, mounts)[0, :, 2]


def foot_static(
    params: MachineParams | None = None, *, force_n: float = 200.0, settle_s: float = 1.0
) -> dict[str, Any]:
    """The machine on its feet pushed down by 4 ``force_n`` (N) at the feet's centre until it
    rests: each foot's sink (m) and stiffness force_n / sink (N/m), beside the parameter."""
    params = params or thesis_2002()
    if not force_n > 0:
        raise InputError("--force-n", force_n, "a push > 0 N")
    washer, mounts = _machine_on_its_feet(params)
    m, d = washer.model, washer.data
    before = _mount_heights(washer, mounts)
    loads_before = washer.foot_forces()[:, 2].copy()
    _push(washer, len(names.FEET) * force_n)
    steps = int(round(settle_s / m.opt.timestep))
    for _ in range(steps):
        _push(washer, len(names.FEET) * force_n)  # (the point follows the cabinet)
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    sink = before - _mount_heights(washer, mounts)
    added = washer.foot_forces()[:, 2] - loads_before
    return {
        "rig": "foot_static",
        "timestep_s": float(m.opt.timestep),
        "force_n": force_n,
        "sink_m": dict(zip(names.FEET, sink.tolist(), strict=True)),
        "added_load_n": dict(zip(names.FEET, added.tolist(), strict=True)),
        "static_stiffness_n_per_m": float(np.mean(added / sink)),
        "foot_kind": params.cabinet.foot_kind,
        "stiffness_specified_n_per_m": params.cabinet.foot_stiffness,
        "velocity_m_s": float(np.abs(d.qvel).max()),
    }


def foot_dynamic(
    params: MachineParams | None = None,
    *,
    force_n: float = 100.0,
    freq_hz: float | None = None,
    settle_s: float = 1.0,
    cycles: int = 10,
) -> dict[str, Any]:
    """The machine on its feet under a vertical force 4 ``force_n`` sin(omega t) (N) at the
    feet's centre, at ``freq_hz`` (default cabinet.foot_loss_freq_hz): after ``settle_s`` the
    loop of each foot's floor force N_i against its mount's height z_i over ``cycles``
    periods: E_i = -closed integral of N_i dz_i per cycle (J), X_i the amplitude of z_i (m),
    the loss factor eta = E_i / (pi k X_i^2) with k = cabinet.foot_stiffness (mean of the
    feet), beside cabinet.foot_loss_factor."""
    params = params or thesis_2002()
    c = params.cabinet
    freq = c.foot_loss_freq_hz if freq_hz is None else freq_hz
    if not force_n > 0:
        raise InputError("--force-n", force_n, "an amplitude > 0 N")
    if not freq > 0:
        raise InputError("--freq-hz", freq, "a frequency > 0 Hz")
    washer, mounts = _machine_on_its_feet(params)
    m, d = washer.model, washer.data
    dt = float(m.opt.timestep)
    omega = 2.0 * math.pi * freq
    settle = int(round(math.ceil(settle_s * freq) / freq / dt))  # whole periods
    measure = int(round(cycles / freq / dt))
    heights, loads = np.empty((measure + 1, 4)), np.empty((measure + 1, 4))
    for k in range(settle + measure + 1):
        if k >= settle:
            heights[k - settle] = _mount_heights(washer, mounts)
            loads[k - settle] = washer.foot_forces()[:, 2]
        _push(washer, len(names.FEET) * force_n * math.sin(omega * d.time))
        mujoco.mj_step(m, d)
    # work of the floor's force on the cabinet through each foot, per cycle (trapezoids)
    work = np.sum(0.5 * (loads[1:] + loads[:-1]) * np.diff(heights, axis=0), axis=0) / cycles
    energy = -work  # the loss: what the cabinet puts into each foot and does not get back
    amplitude = 0.5 * (heights.max(axis=0) - heights.min(axis=0))
    eta = energy / (math.pi * c.foot_stiffness * amplitude**2)
    return {
        "rig": "foot_dynamic",
        "timestep_s": dt,
        "force_n": force_n,
        "freq_hz": freq,
        "amplitude_m": dict(zip(names.FEET, amplitude.tolist(), strict=True)),
        "energy_j": dict(zip(names.FEET, energy.tolist(), strict=True)),
        "loss_factor": float(np.mean(eta)),
        "loss_factor_specified": c.foot_loss_factor,
        "damping_ns_per_m": _foot_damping(m),
        "stiffness_specified_n_per_m": c.foot_stiffness,
    }


def _foot_damping(model: mujoco.MjModel) -> float:
    """The rubber foot joint's damper, N s/m (0 for contact feet: no joint)."""
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, names.foot_joint(names.FEET[0]))
    return float(model.dof_damping[model.jnt_dofadr[j]]) if j >= 0 else 0.0


FOOT_DYNAMIC_N = 100.0
"""N per foot: the foot rig's sinusoidal amplitude, about half a foot's share of the weight
(190 N), so that no foot lifts."""


def foot(params: MachineParams | None = None, *, force_n: float = 200.0) -> dict[str, Any]:
    """Both foot rigs (``washsim3d rig foot``): the static stiffness under ``force_n`` per foot
    and the loss factor at cabinet.foot_loss_freq_hz under FOOT_DYNAMIC_N per foot."""
    static = foot_static(params, force_n=force_n)
    dynamic = foot_dynamic(params, force_n=FOOT_DYNAMIC_N)
    return {
        **{k: v for k, v in static.items() if k != "rig"},
        "rig": "foot",
        "loss_factor": dynamic["loss_factor"],
        "loss_factor_specified": dynamic["loss_factor_specified"],
        "freq_hz": dynamic["freq_hz"],
        "damping_ns_per_m": dynamic["damping_ns_per_m"],
        "dynamic_amplitude_m": dynamic["amplitude_m"],
        "dynamic_force_n": dynamic["force_n"],
    }


def _energy(value: float) -> str:
    """An energy for the table: 4 decimals, or 4 significant digits where that would be a
    wall of digits (a friction of 1e300 N printed 300 of them)."""
    return f"{value:.4f}" if abs(value) < 1e6 else f"{value:.4g}"


def _unfollowed(measured: float, expected: float | None) -> list[str]:
    """A line beside a loop that is nowhere near its law (more than 10x apart): the input is
    outside what the rig represents, and its numbers have no meaning."""
    if expected is None or expected <= 0 or 0.1 <= measured / expected <= 10.0:
        return []
    return [
        f"note: the loop is {measured / expected:.3g} x its law's energy: the damper's parameters are "
        "outside what the rig can represent, and these numbers have no meaning"
    ]


def _no_closed_form(result: dict[str, Any]) -> str:
    """Why a damper loop has no expected energy beside it (so it does not read as a gap)."""
    if result.get("bush_series_stiffness_n_per_m") is not None and (result.get("free_stroke_m") or 0) > 0:
        free_mm = result["free_stroke_m"] * 1e3
        return f"   (no closed form for rubber bushes and a {free_mm:g} mm free stroke in series)"
    return ""


def table(result: dict[str, Any]) -> list[str]:
    """Plain-text lines of a rig's result."""
    if "energy_j" in result:
        expected = result.get("energy_expected_j")
        return [
            f"damper {result['kind']}: x = {result['amplitude_m']:g} m sin(2 pi {result['freq_hz']:g} t)"
            f" at {result['volts']:g} V (step {result['timestep_s'] * 1e3:.3g} ms)",
            f"energy/cycle [J]     {result['energy_j']:8.4f}"
            + (
                f"   4 F_c X + pi c w X^2 = {_energy(expected)}"
                if expected is not None
                else _no_closed_form(result)
            ),
            *_unfollowed(result["energy_j"], expected),
            f"F_max / F_min [N]    {result['f_max_n']:8.2f} / {result['f_min_n']:.2f}",
            (
                f"law: F_c {result['friction_n']:g} N, c {result['damping_ns_per_m']:g} N s/m"
                if result["friction_n"] is not None
                else "law: Spencer MR (no single F_c, c)"
            ),
        ]
    if result.get("rig") == "foot":
        return [
            f"foot rig: the machine on its {result['foot_kind']} feet (tub welded), "
            f"step {result['timestep_s'] * 1e3:g} ms (specified: the rubber feet's parameters)",
            f"static stiffness [N/m]  {result['static_stiffness_n_per_m']:12.5g}   "
            f"specified {result['stiffness_specified_n_per_m']:.5g} ({result['force_n']:g} N per foot)",
            f"loss factor             {result['loss_factor']:12.4f}   "
            f"specified {result['loss_factor_specified']:.4f} at {result['freq_hz']:g} Hz "
            f"(c = {result['damping_ns_per_m']:.1f} N s/m)",
        ]
    if "restitution" in result:
        rows = [
            f"bumper impact: the tub at {result['speed_m_s']:g} m/s into {result['wall']} "
            f"({result['bumpers']} pads, step {result['timestep_s'] * 1e3:g} ms)",
            f"restitution          {result['restitution']:8.3f}   "
            f"specified {result['restitution_specified']:.3f}",
            f"impulse [N s]        {result['impulse_ns']:8.3f}   "
            f"m_eff v0 (1 + e) = {result['impulse_expected_ns']:.3f} (m_eff {result['m_eff_kg']:.2f} kg)",
            f"peak force [N]       {result['peak_force_n']:8.1f}   bound v0 sqrt(n k m_eff) = "
            f"{result['peak_force_bound_n']:.1f}",
            f"penetration [mm]     {result['penetration_m'] * 1e3:8.3f}   pad deflection "
            f"{result['deflection_m'] * 1e3:.2f} mm",
        ]
    else:
        rows = [
            f"bumper static: {result['force_n']:g} N on each of the {result['bumpers']} top bumpers "
            f"(k = {result['stiffness_n_m']:g} N/m)",
            f"deflection [mm]      {result['deflection_m'] * 1e3:8.4f}   "
            f"F / k = {result['deflection_expected_m'] * 1e3:.4f}",
            f"tub travel [mm]      {result['travel_m'] * 1e3:8.4f}   (pad and contact)",
        ]
    return rows
