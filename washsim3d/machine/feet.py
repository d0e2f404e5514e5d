"""The feet: the cabinet's four contacts with the floor (``cabinet.foot_kind``), a force element.

``contact``: a sphere geom of the cabinet, the soft contact alone; ``rubber``: a pad body on
a vertical slide joint (a spring in N/m and a damper from the loss factor) over a stiff
contact. The springs are set from the compiled pads' contact mass and the machine is
levelled on them. Called by :func:`washsim3d.machine.model.build_model`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import names
from washsim3d.machine.geometry import box_shell_inertia
from washsim3d.machine.geometry import parallel_axis as _parallel_axis
from washsim3d.machine.params import MachineParams


def foot_positions_in_cabinet(params: MachineParams) -> np.ndarray:
    """Each foot pad body's origin (its sphere's centre, the spring unloaded) in the cabinet
    frame, (4, 3) m (order names.FEET); a positive height offset lengthens the foot."""
    c = params.cabinet
    hx, hy = c.depth / 2, c.width / 2
    rows = []
    for index, foot in enumerate(names.FEET):
        sx = 1.0 if "front" in foot else -1.0
        sy = 1.0 if "left" in foot else -1.0
        rows.append(
            [sx * (hx - c.foot_inset), sy * (hy - c.foot_inset), c.foot_radius - c.foot_height_offsets[index]]
        )
    return np.array(rows)


def foot_contact_stiffness(params: MachineParams, invweight: float) -> float:
    """Static stiffness of a foot pad's soft contact with the floor, N/m. MuJoCo's contact
    (solimp d0 = d_width = d, solref (tau, zeta)) rests where d k r = (1 - d) a0, its mass
    the inverse of the pad body's translational ``invweight`` (model.body_invweight0, 1/kg:
    the mean over x, y, z, so the cabinet's share counts): r = (1 - d) (tau zeta)^2 F
    invweight, so k_c = 1 / ((1 - d) (tau zeta)^2 invweight). Measured at home (d = 0.95,
    zeta = 1): 16.4 um at 182.5 N, this 16.4 um, at every step and damping; the foot rig's
    static stiffness checks it for the nominal set."""
    c, p = params.cabinet, params.physics
    timeconst = max(c.foot_contact_timeconst, 2 * p.timestep)
    ratio = c.foot_contact_dampratio  # solref's stiffness 1 / (d^2 tau^2 ratio^2)
    return 1.0 / ((1.0 - c.foot_contact_impedance) * (timeconst * ratio) ** 2 * invweight)


def foot_spring_stiffness(params: MachineParams, invweight: float) -> float:
    """The foot joint's spring, N/m: in series with its contact (foot_contact_stiffness) it
    gives the foot's stiffness cabinet.foot_stiffness, 1/k = 1/k_spring + 1/k_contact."""
    k, k_contact = params.cabinet.foot_stiffness, foot_contact_stiffness(params, invweight)
    if k_contact <= 1.25 * k:
        raise InputError(
            "cabinet.foot_stiffness",
            k,
            f"< {k_contact / 1.25:g} N/m: the foot's contact at this step and pad mass must be stiffer "
            "(raise cabinet.foot_pad_mass or lower cabinet.foot_contact_timeconst)",
        )
    return 1.0 / (1.0 / k - 1.0 / k_contact)


def foot_joint_damping(params: MachineParams, invweight: float) -> float:
    """The foot joint's damper, N s/m: the spring k_s (foot_spring_stiffness) with this
    damper c, in series with the contact k_c, has the loss factor cabinet.foot_loss_factor
    eta at omega = 2 pi cabinet.foot_loss_freq_hz. With b = c omega the series element's
    loss factor is b / (k_s + (k_s^2 + b^2) / k_c); solved for b (the smaller root). A rigid
    contact gives c = eta k / omega."""
    c = params.cabinet
    k_s, k_c = foot_spring_stiffness(params, invweight), foot_contact_stiffness(params, invweight)
    eta = c.foot_loss_factor
    omega = 2.0 * math.pi * c.foot_loss_freq_hz
    if eta == 0.0:
        return 0.0
    q = eta / k_c
    disc = 1.0 - 4.0 * q * eta * (k_s + k_s**2 / k_c)
    if disc <= 0:
        raise InputError("cabinet.foot_loss_factor", eta, "a loss factor the foot's contact can carry")
    return (1.0 - math.sqrt(disc)) / (2.0 * q) / omega


def _set_foot_springs(spec: mujoco.MjSpec, params: MachineParams, model: mujoco.MjModel) -> None:
    """Each foot joint's spring and damper from its compiled pad's contact mass
    (foot_spring_stiffness, foot_joint_damping), checked for the step: sqrt(k / m) dt < 2
    (the explicit spring) and dt c / m <= 1.1 (measured) on the pad."""
    p = params.physics
    for foot in names.FEET:
        if not names.has_joint(model, names.foot_joint(foot)):
            continue
        invweight = float(model.body_invweight0[model.body(names.foot_pad(foot)).id][0])
        spring = foot_spring_stiffness(params, invweight)
        lightest = spring * (p.timestep / 2.0) ** 2
        if params.cabinet.foot_pad_mass <= lightest:
            raise InputError(
                "cabinet.foot_pad_mass",
                params.cabinet.foot_pad_mass,
                f"> {lightest:g} kg (sqrt(k / m) * timestep < 2 at {p.timestep:g} s)",
            )
        damping = foot_joint_damping(params, invweight)
        # measured on the machine at rest (0.5 ms): the pad's implicit damper and its
        # explicit contact force fight when dt c / m is much above 1 (1.2 rocked the
        # machine, 1.5 hopped it)
        if p.timestep * damping / params.cabinet.foot_pad_mass > 1.1:
            raise InputError(
                "cabinet.foot_pad_mass",
                params.cabinet.foot_pad_mass,
                f">= {p.timestep * damping / 1.1:g} kg (timestep x foot damping {damping:.4g} N s/m / "
                f"pad mass <= 1.1 at {p.timestep:g} s)",
            )
        joint = spec.joint(names.foot_joint(foot))
        joint.stiffness = [spring, 0.0, 0.0]
        joint.damping = [damping, 0.0, 0.0]


CONTACT_FOOT_IMPEDANCE = (0.9, 0.95, 0.001, 0.5, 2.0)
"""solimp of the contact feet: MuJoCo's default (the MJCF file's class foot)."""


def _apply_feet(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """The feet (cabinet.foot_kind). ``contact``: each foot a sphere geom of the cabinet
    body, the soft contact alone (solref foot_timeconst), as the MJCF file has them.
    ``rubber``: each foot's sphere moved onto its own pad body, a child of the cabinet on a
    vertical slide joint (the rubber: a joint spring in N/m and a damper from the loss
    factor), over a stiff contact with the floor; the pads' mass is taken from the cabinet
    (_cabinet_less_pads)."""
    c, p = params.cabinet, params.physics
    if c.foot_kind == "rubber" and 4 * c.foot_pad_mass >= c.mass:
        raise InputError("cabinet.foot_pad_mass", c.foot_pad_mass, f"< {c.mass / 4:g} kg (cabinet.mass / 4)")
    # RK4 integrates joint damping explicitly (c / m ~ 1e3 1/s): its rubber pads ride
    # rigidly on the cabinet, only their stiff contact remains, as for the bumpers
    sprung = c.foot_kind == "rubber" and p.integrator != "RK4"
    timeconst = max(c.foot_contact_timeconst, 2 * p.timestep)  # MuJoCo's refsafe: 2 steps
    cabinet = spec.body(names.CABINET)
    for index, (foot, pos) in enumerate(zip(names.FEET, foot_positions_in_cabinet(params), strict=True)):
        geom = spec.geom(foot)
        if c.foot_kind == "contact":
            geom.pos = pos
            geom.size = [c.foot_radius, 0, 0]
            geom.friction = [params.floor.foot_friction(index), 0.005, 0.0001]
            geom.solref = [c.foot_timeconst, 1.0]
            continue
        look = {"rgba": list(geom.rgba), "priority": geom.priority, "condim": geom.condim}
        spec.delete(geom)
        body = cabinet.add_body(name=names.foot_pad(foot), pos=pos)
        body.add_geom(
            name=foot,
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[c.foot_radius, 0, 0],
            mass=c.foot_pad_mass,
            contype=1,
            conaffinity=1,
            friction=[params.floor.foot_friction(index), 0.005, 0.0001],
            solref=[timeconst, c.foot_contact_dampratio],
            solimp=[c.foot_contact_impedance, c.foot_contact_impedance, 0.001, 0.5, 2.0],
            **look,
        )
        if sprung:
            # the spring and damper in series with the contact: set once the pad's contact
            # mass is known (_set_foot_springs); the foot's own law until then
            body.add_joint(
                name=names.foot_joint(foot),
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=[0.0, 0.0, 1.0],
                stiffness=[c.foot_stiffness, 0.0, 0.0],
                damping=[c.foot_damping, 0.0, 0.0],
            )


def _cabinet_less_pads(params: MachineParams) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass (kg), centre (3,) m and inertia (3, 3) kg m^2 about it of the cabinet body
    without its four foot pads (solid spheres at their bodies' origins), cabinet frame."""
    c = params.cabinet
    mass = c.mass
    com = np.array([0.0, 0.0, c.height / 2 + c.foot_radius])
    inertia = np.diag(box_shell_inertia(c.mass, (c.depth, c.width, c.height - 2 * c.foot_radius)))
    pads = foot_positions_in_cabinet(params)
    m = c.foot_pad_mass
    rest = mass - len(pads) * m
    rest_com = (mass * com - m * pads.sum(axis=0)) / rest
    own = 0.4 * m * c.foot_radius**2 * np.eye(3)  # a solid sphere about its centre
    rest_inertia = inertia + _parallel_axis(mass, com - rest_com)
    for pad in pads:
        rest_inertia -= own + _parallel_axis(m, pad - rest_com)
    return rest, rest_com, rest_inertia


def foot_loads(params: MachineParams, model: mujoco.MjModel) -> np.ndarray:
    """Each foot spring's static load on a level floor, (4,) N (order names.FEET): the
    machine's weight less the pads', shared as a levelled rigid cabinet on four equal
    springs shares it (no twist between the diagonals): F_i = W/4 (1 + x_c/x_i + y_c/y_i),
    (x_c, y_c) the centre of that weight, (x_i, y_i) the foot, cabinet frame at qpos0."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    cabinet = model.body(names.CABINET).id
    total = float(model.body_subtreemass[cabinet])
    c = params.cabinet
    pads = foot_positions_in_cabinet(params)
    above = total - len(pads) * c.foot_pad_mass
    centre = (total * data.subtree_com[cabinet] - c.foot_pad_mass * pads.sum(axis=0)) / above
    weight = above * params.physics.gravity
    return weight / 4.0 * (1.0 + centre[0] / pads[:, 0] + centre[1] / pads[:, 1])


def _level_feet(spec: mujoco.MjSpec, params: MachineParams, model: mujoco.MjModel) -> None:
    """Level the machine on its feet, as an installer turns the levelling feet: each foot
    spring's unloaded length (springref) set so that under its static load (foot_loads) every
    foot sinks alike (spring and contact, F_i / k in series), so home has the cabinet level
    (cabinet.foot_height_offsets then unlevel it on purpose)."""
    if not names.has_joint(model, names.foot_joint(names.FEET[0])):
        return
    loads = foot_loads(params, model)
    for foot, load in zip(names.FEET, loads, strict=True):
        # the joint's positive sense lifts the foot into the cabinet: a heavier foot is
        # lengthened by its extra sink
        sink = (loads.mean() - load) / params.cabinet.foot_stiffness
        spec.joint(names.foot_joint(foot)).springref = float(sink)
