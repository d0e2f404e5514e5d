"""The bumpers: pads on the tub that strike the cabinet's walls (a force element of contacts).

:func:`_apply_bumpers` places each pad and its solid stop (``params.BumperParams``);
:func:`_set_bumper_laws` gives each pad's contact its Kelvin-Voigt law once the model is
compiled (it needs the contact's mass scale); :func:`_take_pads_from_tub` keeps the tub's
mass, centre and inertia those of the tub without bumpers. Called by
:mod:`washsim3d.machine.model`.

Why a contact law and not a sprung pad: until issue 23 each pad rode on its own slide joint
(a joint spring and damper over a stiff contact), 25 of the machine's 46 DOFs (measured:
the bare step 35 against 25 us from the same state of a held-out case, CPU time). A contact in
MuJoCo's direct solref format (-stiffness, -damping) at a near-zero impedance d is that
same spring and damper without the DOF: the solver's force is then
f = -(stiffness r + damping r') / diagApprox (1 - d) to within d, diagApprox the contact's
fixed mass scale (the two bodies' body_invweight0), so stiffness = k diagApprox and
damping = c diagApprox give the pad's k (N/m) and c (N s/m) in any configuration.
"""

from __future__ import annotations

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import geometry, names
from washsim3d.machine.geometry import parallel_axis as _parallel_axis
from washsim3d.machine.geometry import quat_multiply, quat_rotate
from washsim3d.machine.params import MachineParams

PAD_IMPEDANCE = 0.001
"""solimp d of the pads' contacts: small, so the solver's force is the direct-format law
(k r + c r') to within d (0.1 %) whatever the contact's true effective mass; its friction
rows share it (their time constant: :func:`pad_friction_timeconst`)."""


def _apply_bumpers(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """Place every bumper pad and its solid stop (their laws: :func:`_set_bumper_laws`)."""
    b = params.bumpers
    for name, gap in geometry.bumper_free_clearance(params).items():
        if gap <= 0:
            raise InputError(
                "bumpers.thickness",
                b.thickness,
                f"a pad clear of its wall at rest ({name}: {gap * 1e3:.1f} mm)",
            )
    for name, spot in geometry.bumper_layout(params).items():
        spec.body(name).pos = spot["centre"]
        pad = spec.geom(names.bumper_pad(name))
        pad.size = [b.radius, 0.0, 0.0]
        pad.mass = b.pad_mass
        pair = spec.pair(names.bumper_pair(name))
        pair.friction = [b.friction, b.friction, 0.005, 0.0001, 0.0001]
        pair.solimp = [PAD_IMPEDANCE, PAD_IMPEDANCE, 0.001, 0.5, 2.0]
        pair.solreffriction = [pad_friction_timeconst(params), 1.0]
        # the solid stop: a sphere on the tub body that meets the wall where the pad is
        # compressed to its thickness (its tip the outline's corner next to the pad: the
        # pad's compression is its contact's depth); stiff and mass-scaled, paired with its
        # wall only, so it may stand beyond the outline elsewhere
        stop = spec.geom(names.bumper_stop(name))
        stop.size = [b.radius, 0.0, 0.0]
        stop.pos = spot["guard"] - b.radius * spot["normal"]
        stop_pair = spec.pair(names.bumper_stop_pair(name))
        stop_pair.friction = pair.friction
        # solid: the stiffest contact MuJoCo allows at this step (refsafe: 2 steps)
        stop_pair.solref = [2.0 * params.physics.timestep, 1.0]
        stop_pair.solimp = [b.contact_impedance, b.contact_impedance, 0.001, 0.5, 2.0]


def pad_friction_timeconst(params: MachineParams) -> float:
    """s: the time constant of a pad contact's friction rows. At the pads' near-zero
    impedance the solver's friction is an explicit viscous drag (capped by the cone) of
    c_v = 2 impratio m / tau on the contact's mass m: stable only while c_v dt / m < 2, so
    tau = 4 impratio dt keeps it at 0.5 (2 steps, the positive format's floor, made the
    tub run away at the 1000 rpm spin: c_v dt / m = 10). c_v is then m / (2 dt), 61 kN s/m
    for the tub at 0.5 ms: the pad slides at Coulomb's mu N from a few mm/s."""
    p = params.physics
    return 4.0 * p.impratio * p.timestep


def pad_law(params: MachineParams) -> dict[str, tuple[float, float]]:
    """Each pad's Kelvin-Voigt law (k N/m, c N s/m): k the pad's, c from its restitution on
    its rig mass, the suspended mass M shared by the n bumpers facing its wall (the tub
    launched squarely at a wall is stopped by all n at once)."""
    b = params.bumpers
    facing = {wall: sum(names.bumper_wall(n) == wall for n in names.BUMPERS) for wall in names.WALLS}
    return {
        name: (b.stiffness, b.damping(params.suspended_mass / facing[names.bumper_wall(name)]))
        for name in names.BUMPERS
    }


def _set_bumper_laws(spec: mujoco.MjSpec, params: MachineParams, model: mujoco.MjModel) -> None:
    """Each pad pair's direct solref from its law (:func:`pad_law`) and its contact's mass
    scale in ``model`` (compiled from ``spec``): the pad body's and its wall body's
    translational body_invweight0, which MuJoCo's diagApprox of a contact row is."""
    for name, (k, c) in pad_law(params).items():
        pair = spec.pair(names.bumper_pair(name))
        if pair is None:  # Constraints(contacts=False) removed it
            continue
        pad = model.body(name).id
        wall = int(model.geom_bodyid[model.geom(names.bumper_wall(name)).id])
        scale = float(model.body_invweight0[pad, 0] + model.body_invweight0[wall, 0])
        pair.solref = [-k * scale, -c * scale]


def _take_pads_from_tub(spec: mujoco.MjSpec) -> None:
    """Give the tub body an explicit inertial: its geoms' (shell and counterweights) less
    the bumper pads' (mass, centre and inertia), so that the tub body and its pad bodies
    together have the mass, centre of mass and inertia of the tub without bumpers.

    The geoms' and pads' inertials are those MuJoCo computes (the shell's shellinertia
    included), from a probe spec holding copies of the tub's and the pads' geoms (the tub
    body itself carries the file's explicit inertial, which the compiler would keep);
    pads welded or on slide joints count alike (at rest).
    """
    probe = mujoco.MjSpec()
    tub = probe.worldbody.add_body(name=names.TUB)
    tub.add_freejoint()
    for geom in spec.body(names.TUB).geoms:
        _copy_geom(geom, tub)
    for name in names.BUMPERS:
        source = spec.body(name)
        pad = tub.add_body(name=name, pos=source.pos, quat=source.quat)
        for geom in source.geoms:
            _copy_geom(geom, pad)
    model = probe.compile()
    b = model.body(names.TUB).id
    mass = float(model.body_mass[b])
    com = model.body_ipos[b].copy()
    inertia = _rotated_inertia(model.body_iquat[b], model.body_inertia[b])
    pads = []
    for name in names.BUMPERS:
        p = model.body(name).id
        centre = model.body_pos[p] + quat_rotate(model.body_quat[p], model.body_ipos[p])
        rot = quat_multiply(model.body_quat[p], model.body_iquat[p])
        pads.append((float(model.body_mass[p]), centre, _rotated_inertia(rot, model.body_inertia[p])))
    rest = mass - sum(m for m, _, _ in pads)
    rest_com = (mass * com - sum(m * c for m, c, _ in pads)) / rest
    # about rest_com: the geoms' inertia (moved there) less each pad's (moved there)
    rest_inertia = inertia + _parallel_axis(mass, com - rest_com)
    for m, c, i in pads:
        rest_inertia -= i + _parallel_axis(m, c - rest_com)
    principal = np.linalg.eigvalsh(rest_inertia)
    if principal[0] <= 0 or principal[0] + principal[1] < principal[2]:
        raise InputError("bumpers.pad_mass", pads[0][0], "pads light enough to take from the tub's inertia")
    body = spec.body(names.TUB)
    body.explicitinertial = True
    body.mass = rest
    body.ipos = rest_com
    body.fullinertia = [
        rest_inertia[0, 0],
        rest_inertia[1, 1],
        rest_inertia[2, 2],
        rest_inertia[0, 1],
        rest_inertia[0, 2],
        rest_inertia[1, 2],
    ]


def _copy_geom(source: mujoco.MjsGeom, body: mujoco.MjsBody) -> None:
    """A copy of ``source``'s shape, placement and mass on ``body`` (no contact, no visuals)."""
    body.add_geom(
        type=source.type,
        size=source.size,
        fromto=source.fromto,
        pos=source.pos,
        quat=source.quat,
        mass=source.mass,
        density=source.density,
        typeinertia=source.typeinertia,
    )


def _rotated_inertia(quat: np.ndarray, diag: np.ndarray) -> np.ndarray:
    """Inertia (3, 3) kg m^2 in the parent frame of a principal frame ``quat`` (4,)."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    r = mat.reshape(3, 3)
    return r @ np.diag(diag) @ r.T
