"""Build the MuJoCo model: the MJCF topology of ``mjcf/washer`` with values from params.

One function, :func:`build_model`, turns a :class:`~washsim3d.machine.params.MachineParams` and a
:class:`Constraints` (which joints of the same machine are kept) into an ``MjModel`` whose
``home`` keyframe is static equilibrium. The spring rest lengths are solved so that the
tub's joints are at zero at equilibrium; the cabinet's height on its soft feet is found
by letting it settle. The feet (:mod:`washsim3d.machine.feet`) and the bumpers
(:mod:`washsim3d.machine.bumpers`), the two contact force elements, are built in modules of
their own.

Over 500 lines because it is one concern, the build: each optional element (side damper,
strut mounts, the dampers' bushes and free stroke) is added where its parameters ask, next
to the anchors it needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import geometry, names
from washsim3d.machine.bumpers import _apply_bumpers, _set_bumper_laws, _take_pads_from_tub
from washsim3d.machine.feet import _apply_feet, _cabinet_less_pads, _level_feet, _set_foot_springs
from washsim3d.machine.geometry import box_shell_inertia
from washsim3d.machine.laundry import apply_laundry, lump_bodies
from washsim3d.machine.params import MachineParams

TUB_DOFS = ("x", "y", "z", "rot")


@dataclass(frozen=True, kw_only=True)
class Constraints:
    """Which joints of the machine are kept: the same MJCF, constrained towards one DOF.

    ``tub_dofs`` lists the tub joints kept: ``"x"``, ``"y"``, ``"z"`` (slides) and
    ``"rot"`` (the ball joint). ``cabinet_fixed`` welds the cabinet to the floor;
    ``drum_locked`` welds the drum to the tub (for modal analysis); ``contacts`` False
    removes the bumpers' contact pairs (the free suspension: the tub passes through the
    cabinet, e.g. for a lossless energy check). ``friction_stuck`` holds every friction
    element that sticks at small strokes (:data:`STICKING_TENDONS` with a
    ``frictionloss``: the friction dampers, the friction struts and the side damper) at its
    home length by a tendon equality
    constraint, its friction removed: the machine as it is while they stick (for modal
    analysis; a compliance in series with the element, between its ends and their bodies,
    stays compliant). The gasket is not held (its friction is rubber hysteresis).
    ``free_stroke_locked`` removes the friction dampers' free-stroke joints (their sleeves
    welded to the mounts: for modal analysis of sliding friction, whose free stroke is then
    in the describing function's 1 - s / X).
    """

    cabinet_fixed: bool = False
    tub_dofs: tuple[str, ...] = TUB_DOFS
    drum_locked: bool = False
    contacts: bool = True
    friction_stuck: bool = False
    free_stroke_locked: bool = False

    def __post_init__(self) -> None:
        for dof in self.tub_dofs:
            if dof not in TUB_DOFS:
                raise InputError("constraints.tub_dofs", dof, "a subset of " + ", ".join(TUB_DOFS))


FULL = Constraints()

STICKING_TENDONS = (*names.DAMPERS, *names.SPRINGS, names.SIDE_DAMPER)
"""Tendons whose dry friction sticks at small strokes (``Constraints.friction_stuck``): the
friction dampers (thesis eq. 2.1), the friction struts and the side damper (Tuerkay et al.
1995). The gasket's 0.5 N elements are left out: their friction stands for the rubber's
hysteresis (a loss factor), a bellows does not lock into a rigid link at small strokes, and
its 0.5 N is overcome by any tub motion (linearised by its describing function instead)."""

STUCK_TIMECONST_STEPS = 2.0
"""The stuck elements' equality constraints: solref time constant in physics steps (MuJoCo's
stiffest stable setting, 2 steps): at 0.25 ms a constraint mode near 300 Hz, far above the
suspension's 1-3 Hz modes, so the held element is rigid for them."""


@dataclass(frozen=True)
class Anchor:
    """Both ends of a two-point force element, in the cabinet and the tub frame."""

    cabinet: np.ndarray = field(repr=False)
    tub: np.ndarray = field(repr=False)


def suspension_anchors(params: MachineParams) -> dict[str, Anchor]:
    """Anchor points of every spring, damper and bellows element, from the parameters."""
    s, t = params.suspension, params.tub
    center = np.array([t.center_x, 0.0, t.center_z])
    anchors: dict[str, Anchor] = {}
    z_top = math.sqrt(max(t.radius**2 - s.spring_y**2, 0.0))
    below = s.spring_mount == "bottom"  # struts from the cabinet base up to the tub's underside
    if below and s.spring_angle != 0:
        raise InputError(
            "suspension.spring_angle",
            s.spring_angle,
            "0 with spring_mount = 'bottom' (the struts stand vertical)",
        )
    for spring in names.SPRINGS:
        x = s.spring_front_x if "front" in spring else s.spring_rear_x
        y = s.spring_y if "left" in spring else -s.spring_y
        tub = np.array([x, y, -z_top if below else z_top])
        if below:
            reach = np.array([0.0, 0.0, -s.spring_length])
        else:  # hanging, leaning spring_angle outwards in the transverse plane
            side = 1.0 if y > 0 else -1.0
            lean = np.array([0.0, side * math.sin(s.spring_angle), math.cos(s.spring_angle)])
            reach = s.spring_length * lean
        anchors[spring] = Anchor(cabinet=center + tub + reach, tub=tub)
    z_bottom = -math.sqrt(max(t.radius**2 - s.damper_y**2, 0.0))
    for damper in names.DAMPERS:
        side = 1.0 if "left" in damper else -1.0
        x = s.damper_left_x if side > 0 else s.damper_right_x
        # fore-aft lean: each base away from the other damper (the left one forward if level)
        ahead = 1.0 if s.damper_left_x >= s.damper_right_x else -1.0
        sx = ahead * side
        tub = np.array([x, side * s.damper_y, z_bottom])
        psi = s.damper_fore_aft_angle
        lean = np.array(
            [
                sx * math.sin(psi),
                side * math.sin(s.damper_angle) * math.cos(psi),
                -math.cos(s.damper_angle) * math.cos(psi),
            ]
        )
        anchors[damper] = Anchor(cabinet=center + tub + s.damper_length * lean, tub=tub)
    for element in names.BELLOWS:
        tub, direction = bellows_element(params, element)
        anchors[element] = Anchor(cabinet=center + tub + s.bellows_length * direction, tub=tub)
    return anchors


def bellows_element(params: MachineParams, element: str) -> tuple[np.ndarray, np.ndarray]:
    """A gasket element's tub anchor (3,) m, tub frame, and its unit axis (3,) towards its
    cabinet anchor: radial ones point out from the ring and lean ``bellows_angle`` forward;
    tangential ones (names.BELLOWS_TANGENTIAL, at 45, 135, 225, 315 deg) point along the
    ring, alternately anticlockwise and clockwise, with the same forward lean."""
    s, t = params.suspension, params.tub
    a = s.bellows_angle
    if element in names.BELLOWS_RADIAL:
        dy, dz = {
            "bellows_top": (0.0, 1.0),
            "bellows_bottom": (0.0, -1.0),
            "bellows_left": (1.0, 0.0),
            "bellows_right": (-1.0, 0.0),
        }[element]
        ring = (dy, dz)
        along = (dy, dz)
    else:
        index = names.BELLOWS_TANGENTIAL.index(element)
        phi = math.radians(45.0 + 90.0 * index)
        sense = 1.0 if index % 2 == 0 else -1.0
        ring = (math.cos(phi), math.sin(phi))
        along = (-sense * math.sin(phi), sense * math.cos(phi))
    tub = np.array([t.front_x, s.bellows_ring_radius * ring[0], s.bellows_ring_radius * ring[1]])
    direction = np.array([math.sin(a), math.cos(a) * along[0], math.cos(a) * along[1]])
    return tub, direction


def optional_anchors(params: MachineParams) -> dict[str, Anchor]:
    """Anchors of the optional elements these parameters build (names.OPTIONAL_ELEMENTS).

    The side damper runs along y from the tub's wall at (side_damper_x, side_damper_z)
    (tub frame, right side) to the right wall's inner face. Each strut-mount spring is
    horizontal and unloaded at home: its tub end at the struts' tub ends (front and rear
    springs at the front and rear struts' x, y = 0, acting along y; left and right springs
    at the struts' y, x = 0, acting along x; to first order a spring along y feels only the
    y motion of its point, which does not depend on that point's y, so one spring stands
    for the two struts of a pair), its cabinet end strut_mount_spring_length away.
    """
    s, t = params.suspension, params.tub
    center = np.array([t.center_x, 0.0, t.center_z])
    anchors: dict[str, Anchor] = {}
    if s.side_damper_built:
        if abs(s.side_damper_z) >= t.radius:
            raise InputError(
                "suspension.side_damper_z", s.side_damper_z, f"within the tub's radius (|z| < {t.radius:g} m)"
            )
        tub = np.array([s.side_damper_x, -math.sqrt(t.radius**2 - s.side_damper_z**2), s.side_damper_z])
        _, _, wall = geometry.wall_inner_faces(params)["cabinet_right"]
        cabinet = center + tub
        cabinet[1] = wall
        anchors[names.SIDE_DAMPER] = Anchor(cabinet=cabinet, tub=tub)
    if s.strut_mount_stiffness > 0:
        ends = suspension_anchors(params)
        z = float(np.mean([ends[spring].tub[2] for spring in names.SPRINGS]))
        arm = s.strut_mount_spring_length
        spots = {
            "strut_mount_front": (np.array([s.spring_front_x, 0.0, z]), np.array([0.0, arm, 0.0])),
            "strut_mount_rear": (np.array([s.spring_rear_x, 0.0, z]), np.array([0.0, arm, 0.0])),
            "strut_mount_left": (np.array([0.0, s.spring_y, z]), np.array([arm, 0.0, 0.0])),
            "strut_mount_right": (np.array([0.0, -s.spring_y, z]), np.array([arm, 0.0, 0.0])),
        }
        for name, (tub, reach) in spots.items():
            anchors[name] = Anchor(cabinet=center + tub + reach, tub=tub)
    return anchors


def _add_optional_elements(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """Build the side damper and the strut-mount springs where their parameters ask for
    them (thesis_2002 has neither: its model is the MJCF file's)."""
    s = params.suspension
    cabinet, tub_body = spec.body(names.CABINET), spec.body(names.TUB)
    for name, anchor in optional_anchors(params).items():
        cab_site, tub_site = names.optional_sites(name)
        cabinet.add_site(name=cab_site, pos=anchor.cabinet, group=3, size=[0.008, 0, 0])
        tub_body.add_site(name=tub_site, pos=anchor.tub, group=3, size=[0.008, 0, 0])
        tendon = spec.add_tendon(name=name, width=0.008)
        tendon.wrap_site(cab_site)
        tendon.wrap_site(tub_site)
        if name == names.SIDE_DAMPER:
            tendon.damping = [s.side_damper_damping, 0, 0]
            tendon.frictionloss = s.side_damper_friction
            tendon.solref_friction = [params.physics.friction_timeconst, 1.0]
            tendon.rgba = [0.3, 0.3, 0.35, 1]
        else:  # two struts' mounts in one spring (optional_anchors), unloaded at home
            tendon.stiffness = [2.0 * s.strut_mount_lateral_stiffness, 0, 0]
            tendon.springlength = [s.strut_mount_spring_length, s.strut_mount_spring_length]
            tendon.rgba = [0.8, 0.7, 0.1, 0.5]


def _add_damper_mounts(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """Put each damper's cabinet end on its rubber bushes (``suspension.damper_bush_*``) and
    give a friction damper its free stroke (``suspension.damper_free_stroke``).

    The two bushes of a damper (one at each end) act in series; identical Kelvin-Voigt
    bushes (stiffness k, damper c = eta k / omega) in series are exactly one of k/2, c/2,
    so one slide joint along the damper's axis at its cabinet end carries both: a small
    body on that joint holds the damper's base site. The damper's own law (frictionloss,
    viscous part, MR force) then acts between that body and the tub, in series with the
    bush: stuck friction strokes the rubber, whose loss damps the tub (real friction
    dampers' mounts; issue 22). MuJoCo integrates the joint's spring and damper itself
    (implicitly), as the feet's.

    The free stroke is a second slide joint along the same axis, limited to +/-s and
    without a spring (the friction sleeve's lost motion in the damper's body): the friction
    carries the sleeve along until it reaches a stop, and only then slides, so a stroke of
    amplitude X dissipates 4 F (X - s) per cycle and one below s none (``washsim3d rig
    damper``). Its stops are MuJoCo joint limits as stiff as the friction (time constant
    2 steps). The bodies share ``damper_bush_mass`` (the damper's own mass, taken from the
    cabinet's)."""
    s = params.suspension
    if not (s.bushes_built or s.free_stroke_built):
        return
    cabinet = spec.body(names.CABINET)
    bodies = int(s.bushes_built) + int(s.free_stroke_built)
    stiff = [2.0 * params.physics.timestep, 1.0]
    for damper, anchor in suspension_anchors(params).items():
        if damper not in names.DAMPERS:
            continue
        cab_site, _ = names.element_sites(damper)
        axis = (np.array([params.tub.center_x, 0.0, params.tub.center_z]) + anchor.tub) - anchor.cabinet
        axis = axis / np.linalg.norm(axis)
        parent, pos = cabinet, anchor.cabinet
        if s.bushes_built:
            parent = _damper_mount_body(parent, names.damper_bush(damper), pos, s.damper_bush_mass / bodies)
            parent.add_joint(
                name=names.damper_bush_joint(damper),
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=axis,
                stiffness=[s.bush_series_stiffness, 0, 0],
                damping=[s.bush_series_damping, 0, 0],
            )
            pos = np.zeros(3)
        if s.free_stroke_built:
            parent = _damper_mount_body(parent, names.damper_sleeve(damper), pos, s.damper_bush_mass / bodies)
            parent.add_joint(
                name=names.damper_free_stroke_joint(damper),
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=axis,
                limited=True,
                range=[-s.damper_free_stroke, s.damper_free_stroke],
                # a little viscous loss keeps the free sleeve from rattling between its
                # stops (0.5 N s/m: 0.25 N at 0.5 m/s, 0.3 % of a 99 N friction)
                damping=[FREE_STROKE_SLEEVE_DAMPING, 0, 0],
                solref_limit=stiff,
            )
        spec.delete(spec.site(cab_site))
        parent.add_site(name=cab_site, pos=[0.0, 0.0, 0.0], group=3, size=[0.008, 0, 0])
        # MuJoCo's soft friction constraint has a stiffness m_eff / timeconst^2, m_eff now the
        # mount body's (not the cabinet's): the stiffest stable time constant, 2 steps, keeps it
        # 30x the bushes' (washsim3d rig damper: the series loop's energy within 1 %)
        spec.tendon(damper).solref_friction = stiff
    # the machine's mass stays exact; the cabinet body keeps its centre and inertia, so the
    # cabinet with its two 0.3 kg damper bodies at the base sits about 15 mm lower (of 0.44 m)
    cabinet.mass = cabinet.mass - len(names.DAMPERS) * s.damper_bush_mass


FREE_STROKE_SLEEVE_DAMPING = 0.5
"""N s/m on each free-stroke joint (``_add_damper_mounts``)."""


def _damper_mount_body(parent: mujoco.MjsBody, name: str, pos: np.ndarray, mass: float) -> mujoco.MjsBody:
    """One body of a damper's mount chain (bush, free-stroke sleeve): a small black sphere
    that no contact sees, ``mass`` kg."""
    body = parent.add_body(name=name, pos=pos)
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.012, 0, 0],
        mass=mass,
        contype=0,
        conaffinity=0,
        group=2,
        rgba=[0.1, 0.1, 0.1, 1],
    )
    return body


def _apply_values(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """Write every parameter value into the spec (the MJCF keeps only the topology)."""
    p, t, d, load, s = (
        params.physics,
        params.tub,
        params.drum,
        params.load,
        params.suspension,
    )
    spec.option.timestep = p.timestep
    if p.friction_timeconst < 2 * p.timestep:
        raise InputError(
            "physics.friction_timeconst",
            p.friction_timeconst,
            f">= 2 x physics.timestep = {2 * p.timestep:g} s (MuJoCo's stability rule)",
        )
    spec.option.integrator = {
        "Euler": mujoco.mjtIntegrator.mjINT_EULER,
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    }[p.integrator]
    spec.option.impratio = p.impratio
    spec.option.noslip_iterations = int(p.noslip_iterations)
    spec.option.gravity = [0.0, 0.0, -p.gravity]

    cabinet = spec.body(names.CABINET)
    cabinet.explicitinertial = True
    for name, (size, pos) in geometry.cabinet_walls(params).items():
        spec.geom(name).size = size
        spec.geom(name).pos = pos
    _apply_feet(spec, params)
    if params.cabinet.foot_kind == "rubber":
        # the foot pads are part of the cabinet: its body keeps the rest, so the cabinet
        # with its pads has the mass, centre and inertia of the cabinet without them
        mass, com, inertia = _cabinet_less_pads(params)
    else:  # the thin-walled box, its feet massless geoms
        c = params.cabinet
        mass, com = c.mass, np.array([0.0, 0.0, c.height / 2 + c.foot_radius])
        inertia = np.diag(box_shell_inertia(c.mass, (c.depth, c.width, c.height - 2 * c.foot_radius)))
    cabinet.mass = mass
    cabinet.ipos = com
    # principal axes (the level feet's are the cabinet's own; offsets tilt them slightly)
    principal, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, axes.flatten())
    cabinet.inertia = principal
    cabinet.iquat = quat
    if np.allclose(inertia, np.diag(np.diag(inertia)), atol=1e-12):
        cabinet.inertia = np.diag(inertia)
        cabinet.iquat = [1.0, 0.0, 0.0, 0.0]

    spec.body(names.TUB).pos = [t.center_x, 0.0, t.center_z]
    shell = spec.geom(names.TUB_SHELL)
    shell.size = [t.radius, 0, 0]
    shell.fromto = [t.rear_x, 0, 0, t.front_x, 0, 0]
    pads = len(names.BUMPERS) * params.bumpers.pad_mass
    if pads >= t.shell_mass:
        raise InputError(
            "bumpers.pad_mass",
            params.bumpers.pad_mass,
            f"< {t.shell_mass / len(names.BUMPERS):g} kg (tub.shell_mass / bumpers)",
        )
    # the pads are part of the shell: build_spec takes their mass, centre and inertia
    # out of the tub body (_take_pads_from_tub), so the tub with its pads is the tub
    # without bumpers
    shell.mass = t.shell_mass
    spec.geom(names.TUB_COUNTERWEIGHT_FRONT).mass = t.counterweight_front_mass
    top = spec.geom(names.TUB_COUNTERWEIGHT_TOP)
    top.mass = t.counterweight_top_mass
    top.size = list(t.counterweight_top_half_size)
    top.pos = [0.0, 0.0, t.counterweight_top_z]
    _apply_bumpers(spec, params)

    drum = spec.geom(names.DRUM_SHELL)
    drum.size = [d.radius, 0, 0]
    drum.fromto = [-d.half_length, 0, 0, d.half_length, 0, 0]
    drum_body = spec.body(names.DRUM)
    drum_body.mass = d.mass
    drum_body.inertia = [d.axial_inertia, d.transverse_inertia, d.transverse_inertia]
    bearing = d.bearing_damping + d.bearing_damping_per_kg * load.bearing_mass
    if bearing < 0:
        raise InputError(
            "load.balanced_mass", load.bearing_mass, "a load whose fitted bearing damping B >= 0"
        )
    spec.joint(names.DRUM_SPIN).damping = [bearing, 0.0, 0.0]
    laundry = spec.geom(names.LAUNDRY_SHELL)
    laundry.size = [load.laundry_radius, 0, 0]
    half = params.laundry_half_length
    laundry.fromto = [-half, 0, 0, half, 0, 0]
    # a laundry load's lumps replace the shell and the point mass (their bodies stay, massless)
    laundry.mass = 0.0 if load.laundry else load.balanced_mass
    unbalance = spec.body(names.UNBALANCE)
    unbalance.pos = [load.unbalance_x, 0.0, -load.unbalance_radius]
    unbalance.mass = 0.0 if load.laundry else load.unbalance_mass

    for name, anchor in suspension_anchors(params).items():
        cab_site, tub_site = names.element_sites(name)
        spec.site(cab_site).pos = anchor.cabinet
        spec.site(tub_site).pos = anchor.tub
    for spring in names.SPRINGS:
        spec.tendon(spring).stiffness = [s.spring_stiffness, 0, 0]
        if s.spring_friction > 0:  # a friction strut: stiction as in the dampers
            spec.tendon(spring).frictionloss = s.spring_friction
            spec.tendon(spring).solref_friction = [p.friction_timeconst, 1.0]
    for damper in names.DAMPERS:
        tendon = spec.tendon(damper)
        # mr: the whole force comes from the callback; friction: MuJoCo's frictionloss gives
        # true stiction (a constraint, not a smoothed sign); bingham: updated at run time.
        tendon.damping = [0.0 if s.damper_kind == "mr" else s.damper_damping, 0, 0]
        tendon.frictionloss = s.damper_friction if s.damper_kind == "friction" else 0.0
        tendon.solref_friction = [p.friction_timeconst, 1.0]
    for element in names.BELLOWS:
        tendon = spec.tendon(element)
        k = s.bellows_stiffness if element in names.BELLOWS_RADIAL else s.bellows_tangential_stiffness
        # progressive law F = k d + k3 d^3 with k3 = k / d_p^2 (tendon polynomial stiffness)
        tendon.stiffness = [k, 0, k / s.bellows_progression_length**2]
        tendon.damping = [s.bellows_damping, 0, 0]
        # rubber hysteresis: a Coulomb level (frictionloss, true stiction like the dampers')
        tendon.frictionloss = s.bellows_friction
        tendon.solref_friction = [p.friction_timeconst, 1.0]
        tendon.springlength = [s.bellows_length, s.bellows_length]

    servo = spec.actuator(names.DRUM_SERVO)
    servo.gainprm[0] = d.servo_gain
    servo.biasprm[2] = -d.servo_gain


def _apply_constraints(spec: mujoco.MjSpec, constraints: Constraints) -> None:
    if constraints.cabinet_fixed:
        spec.delete(spec.joint(names.CABINET_FREE))
    for dof, joint in zip(("x", "y", "z"), names.TUB_SLIDES, strict=True):
        if dof not in constraints.tub_dofs:
            spec.delete(spec.joint(joint))
    if "rot" not in constraints.tub_dofs:
        spec.delete(spec.joint(names.TUB_ROT))
    if constraints.free_stroke_locked:
        for damper in names.DAMPERS:
            joint = spec.joint(names.damper_free_stroke_joint(damper))
            if joint is not None:
                spec.delete(joint)
    if not constraints.contacts:
        for name in names.BUMPERS:
            spec.delete(spec.pair(names.bumper_pair(name)))
            spec.delete(spec.pair(names.bumper_stop_pair(name)))
    if constraints.drum_locked:
        # MjSpec.delete leaves the actuators and sensors that name the joint: drop them too
        for actuator in spec.actuators:
            if actuator.target == names.DRUM_SPIN:
                spec.delete(actuator)
        for sensor in spec.sensors:
            if sensor.objname == names.DRUM_SPIN:
                spec.delete(sensor)
        spec.delete(spec.joint(names.DRUM_SPIN))


def spring_preloads(params: MachineParams, suspended_com_x: float) -> tuple[float, float]:
    """Load of each front and each rear spring at equilibrium, N: tension of a hanging
    spring, compression of a strut below the tub (``suspension.spring_mount``).

    Unloaded bellows and strut-mount springs, force-free dampers: vertical force balance and
    pitch-moment balance about the tub frame give the two vertical loads; a spring leaning
    ``spring_angle`` in the transverse plane carries its vertical load / cos(angle) (the
    left and right springs' lateral pulls cancel, in force and in moment).
    """
    s = params.suspension
    weight = params.suspended_mass * params.physics.gravity / math.cos(s.spring_angle)
    span = s.spring_front_x - s.spring_rear_x
    front = weight * (suspended_com_x - s.spring_rear_x) / (2.0 * span)
    rear = weight * (s.spring_front_x - suspended_com_x) / (2.0 * span)
    if span <= 0 or front < 0 or rear < 0:
        raise InputError(
            "suspension.spring_front_x",
            s.spring_front_x,
            f"springs either side of the suspended centre of mass (x = {suspended_com_x:.4f} m, tub frame)",
        )
    return front, rear


def _suspended_com_x(model: mujoco.MjModel) -> float:
    """x of the suspended mass's centre, tub frame, with every joint at zero (the laundry's
    lumps, bodies of the world that the drum carries, counted at their start places)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    tub = model.body(names.TUB).id
    lumps = lump_bodies(model)
    mass = np.array([model.body_subtreemass[tub], *model.body_mass[lumps]])
    x = np.array([data.subtree_com[tub][0], *data.xpos[lumps][:, 0]])
    return float(mass @ x / mass.sum() - data.xpos[tub][0])


def _settle_cabinet(model: mujoco.MjModel) -> np.ndarray:
    """qpos of static equilibrium: tub joints at zero, cabinet settled on its soft feet.

    The tub is held at its equilibrium (zero) while the cabinet settles, so only the
    feet's penetration is found here; the tub's own equilibrium is exact by construction.
    """
    qpos = model.qpos0.copy()
    lumps = [model.joint(model.body_jntadr[b]).qposadr[0] for b in lump_bodies(model)]
    if not names.has_joint(model, names.CABINET_FREE) and not lumps:
        return qpos
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    hold_q, hold_v = [], []
    for joint in (*names.TUB_SLIDES, names.TUB_ROT):
        if names.has_joint(model, joint):
            j = model.joint(joint)
            width = 1 if j.type[0] == mujoco.mjtJoint.mjJNT_SLIDE else 3
            hold_q.extend(range(j.qposadr[0], j.qposadr[0] + (1 if width == 1 else 4)))
            hold_v.extend(range(j.dofadr[0], j.dofadr[0] + width))
    for _ in range(int(round(1.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
        data.qpos[hold_q] = model.qpos0[hold_q]
        data.qvel[hold_v] = 0.0
    for adr in lumps:  # the laundry's heap settled on the drum's floor
        qpos[adr : adr + 7] = data.qpos[adr : adr + 7]
    if not names.has_joint(model, names.CABINET_FREE):
        return qpos
    cab = model.joint(names.CABINET_FREE).qposadr[0]
    qpos[cab : cab + 7] = data.qpos[cab : cab + 7]  # sinks and tilts a few um on its feet
    for foot in names.FEET:  # and each foot's rubber is compressed under its load
        if names.has_joint(model, names.foot_joint(foot)):
            adr = model.joint(names.foot_joint(foot)).qposadr[0]
            qpos[adr] = data.qpos[adr]
    return qpos


def build_spec(params: MachineParams, *, constraints: Constraints = FULL) -> mujoco.MjSpec:
    """The MjSpec of the machine with these values and constraints (not yet equilibrated:
    no keyframe)."""
    spec = mujoco.MjSpec.from_file(str(names.SCENE_XML))
    _apply_values(spec, params)
    if params.load.laundry:
        apply_laundry(spec, params)
    _add_optional_elements(spec, params)
    _add_damper_mounts(spec, params)
    _apply_constraints(spec, constraints)
    for key in list(spec.keys):  # the file's home suits only its own values and joints
        spec.delete(key)
    _take_pads_from_tub(spec)
    return spec


def build_model(params: MachineParams, *, constraints: Constraints = FULL) -> mujoco.MjModel:
    """Compile the machine; home (keyframe 0) is static equilibrium."""
    spec = _sprung_spec(params, constraints)
    model = spec.compile()
    home = spec.add_key(name=names.HOME_KEY, qpos=_settle_cabinet(model))
    del home
    model = spec.compile()
    if constraints.friction_stuck:
        _hold_sticking_tendons(spec, model)
        model = spec.compile()
    return model


def _hold_sticking_tendons(spec: mujoco.MjSpec, model: mujoco.MjModel) -> None:
    """Hold each of :data:`STICKING_TENDONS` that has dry friction at its home length: a
    tendon equality constraint L - L_0 = a_0 (L_0 the length at qpos0, a_0 = L_home - L_0),
    its frictionloss removed (a held element does not slide). Home stays an equilibrium:
    the constraint holds there and carries no force (the machine is in equilibrium
    without it)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    timeconst = STUCK_TIMECONST_STEPS * float(model.opt.timestep)
    for name in STICKING_TENDONS:
        t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, name)
        if t < 0 or model.tendon_frictionloss[t] <= 0:
            continue
        offset = float(data.ten_length[t] - model.tendon_length0[t])
        spec.add_equality(
            name=f"{name}_stuck",
            type=mujoco.mjtEq.mjEQ_TENDON,
            objtype=mujoco.mjtObj.mjOBJ_TENDON,
            name1=name,
            data=[offset] + [0.0] * 11,
            solref=[timeconst, 1.0],
        )
        spec.tendon(name).frictionloss = 0.0


def check_buildable(params: MachineParams) -> None:
    """Raise the :class:`InputError` that :func:`build_model` would raise for these values,
    at the cost of one compile (no equilibrium compile, no settling)."""
    _sprung_spec(params, FULL)


def _sprung_spec(params: MachineParams, constraints: Constraints) -> mujoco.MjSpec:
    """The spec with its springs' rest lengths set for equilibrium (no keyframe yet)."""
    spec = build_spec(params, constraints=constraints)
    model = spec.compile()
    front, rear = spring_preloads(params, _suspended_com_x(model))
    k = params.suspension.spring_stiffness
    # a hanging spring is stretched by its load, a strut below the tub compressed
    sign = 1.0 if params.suspension.spring_mount == "bottom" else -1.0
    for spring in names.SPRINGS:
        tension = front if "front" in spring else rear
        rest = params.suspension.spring_length + sign * tension / k
        if rest <= 0:
            raise InputError(
                "suspension.spring_stiffness",
                k,
                f"> {tension / params.suspension.spring_length:.1f} N/m "
                "(a softer spring would need a negative rest length)",
            )
        spec.tendon(spring).springlength = [rest, rest]
    _set_foot_springs(spec, params, model)
    _set_bumper_laws(spec, params, model)
    _level_feet(spec, params, model)
    return spec
