"""The bumpers: pads on the tub that strike the cabinet's walls (a force element of contacts).

:func:`_apply_bumpers` places each pad and sets its law (``params.BumperParams``: a sprung,
damped pad over a soft contact with its wall, and a solid stop behind it);
:func:`_take_pads_from_tub` keeps the tub's mass, centre and inertia those of the tub without
bumpers. Called by :func:`washsim3d.machine.model.build_spec`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import geometry, names
from washsim3d.machine.geometry import parallel_axis as _parallel_axis
from washsim3d.machine.geometry import quat_multiply, quat_rotate
from washsim3d.machine.params import MachineParams


def _apply_bumpers(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """Place every bumper pad and set its law (params.BumperParams) and its contact pair."""
    b = params.bumpers
    # MuJoCo's refsafe raises a time constant below 2 steps to 2 steps: say so in the model
    timeconst = max(b.contact_timeconst, 2 * params.physics.timestep)
    # the pad's spring is integrated explicitly (its damper implicitly): stable for
    # omega dt < 2, omega = sqrt(k / m) of the free pad on the tub
    lightest = b.stiffness * (params.physics.timestep / 2.0) ** 2
    if b.pad_mass <= lightest:
        raise InputError(
            "bumpers.pad_mass",
            b.pad_mass,
            f"> {lightest:g} kg (sqrt(k / m) * timestep < 2 at {params.physics.timestep:g} s)",
        )
    for name, gap in geometry.bumper_free_clearance(params).items():
        if gap <= 0:
            raise InputError(
                "bumpers.thickness",
                b.thickness,
                f"a pad clear of its wall at rest ({name}: {gap * 1e3:.1f} mm)",
            )
    facing = {wall: sum(names.bumper_wall(n) == wall for n in names.BUMPERS) for wall in names.WALLS}
    for name, spot in geometry.bumper_layout(params).items():
        wall = names.bumper_wall(name)
        spec.body(name).pos = spot["centre"]
        joint = spec.joint(names.bumper_joint(name))
        joint.axis = spot["normal"]
        joint.stiffness = [b.stiffness, 0.0, 0.0]
        # the rig: the suspended mass launched squarely at the wall, stopped by all its pads
        joint.damping = [b.damping(params.suspended_mass / facing[wall]), 0.0, 0.0]
        # compressed to its thickness the pad is solid: its stop (below) meets the wall, so
        # the joint's limit lies beyond (for a pad in free flight only)
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.range = [-2.0 * b.thickness, b.thickness]
        joint.solref_limit = [timeconst, 1.0]
        joint.solimp_limit = [b.contact_impedance, b.contact_impedance, 0.001, 0.5, 2.0]
        pad = spec.geom(names.bumper_pad(name))
        pad.size = [b.radius, 0.0, 0.0]
        pad.mass = b.pad_mass
        pair = spec.pair(names.bumper_pair(name))
        pair.friction = [b.friction, b.friction, 0.005, 0.0001, 0.0001]
        pair.solref = [timeconst, 1.0]
        pair.solimp = [b.contact_impedance, b.contact_impedance, 0.001, 0.5, 2.0]
        # the solid stop: a sphere on the tub body that meets the wall where the pad is
        # compressed to its thickness (its tip the outline's corner next to the pad, less
        # the pad contact's own give under the pad's solid force k t); the same contact
        # law, on the tub's mass (mass-scaled: hundreds of times stiffer than on the pad);
        # paired with its wall only, so it may stand beyond the outline elsewhere
        give = pad_contact_give(
            params, force=b.stiffness * b.thickness, damping=joint.damping[0], timeconst=timeconst
        )
        stop = spec.geom(names.bumper_stop(name))
        stop.size = [b.radius, 0.0, 0.0]
        stop.pos = spot["guard"] - (b.radius + give) * spot["normal"]
        stop_pair = spec.pair(names.bumper_stop_pair(name))
        stop_pair.friction = pair.friction
        # solid: the stiffest contact MuJoCo allows at this step (refsafe: 2 steps; at the
        # 0.5 ms machine step the pads' own 1 ms, at the active controllers' 0.05 ms 0.1 ms)
        stop_pair.solref = [2.0 * params.physics.timestep, 1.0]
        stop_pair.solimp = pair.solimp
    if params.physics.integrator == "RK4":
        # RK4 integrates joint damping explicitly: a pad's damping rate c/m (about 2e4 1/s)
        # would need steps under 0.1 ms, so its pads ride rigidly on the tub (only the
        # contact's solref remains); the other integrators take the damping implicitly
        for name in names.BUMPERS:
            spec.delete(spec.joint(names.bumper_joint(name)))


def pad_contact_give(params: MachineParams, *, force: float, damping: float, timeconst: float) -> float:
    """How deep a bumper pad's soft contact sinks into its wall at rest under ``force``
    (N), m. MuJoCo's soft contact (solimp d0 = d_width = d, solref (timeconst, 1)) rests
    where d k r = (1 - d) a0 with k = 1 / (d tau^2): r = (1 - d) tau^2 F / m_eff, m_eff the
    pad's mass plus dt c (the implicit integrators add the joint damping c to the mass
    matrix). Measured on the machine (top pads, 6 kN lift): 0.167 mm at 999 N, this 0.168 mm."""
    b = params.bumpers
    mass = b.pad_mass + params.physics.timestep * damping
    return (1.0 - b.contact_impedance) * timeconst**2 * force / mass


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
