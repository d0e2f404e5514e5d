"""The laundry load as lumps in a drum with lifters (``load.model = "laundry"``, issue 24).

The wet load is ``load.lump_count`` soft spheres, each a free body (MuJoCo allows a free
joint only on a child of the world, so the lumps live in the world frame, not under the
drum). The drum gets what they collide with, massless geoms on its body: a wall of
:data:`WALL_SEGMENTS` boxes whose inner faces are a polygon around ``drum.radius``, a back
wall and the door, and ``drum.lifter_count`` lifters. Sphere-box collisions are analytic
(REFERENCES.md). Contacts are chosen by bits, not pairs: lumps collide with lumps and with
the drum's geoms, nothing else of the machine (not the cabinet, feet or floor). The drum's
geoms have the higher priority, so a cloth-drum contact takes their friction and softness,
a cloth-cloth one the lumps'.

The unbalance is measured from the lumps (or the point mass) at every sample by
:func:`unbalance_of_points`; :class:`washsim3d.machine.physics.Washer` applies it to a run.
Called by :func:`washsim3d.machine.model.build_model` only for a laundry load, so a point
load's model is unchanged.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import names
from washsim3d.machine.geometry import quat_rotate
from washsim3d.machine.params import MachineParams

LUMP_BIT = 2
"""Contact bit of the laundry: lumps have contype 2 (and conaffinity 2 | HELD_BIT: they meet
each other), the drum's geoms contype 2 and conaffinity 0 (they meet lumps, never each
other); the feet and the floor use bit 1, every other geom of the machine none."""

HELD_BIT = 4
"""A held lump's contype (conaffinity 0): it meets the free lumps (conaffinity 2 | 4), not the
drum it is welded to, nor another held lump (sim.laundry_hold)."""

WALL_SEGMENTS = 32
"""Boxes in the drum's collision wall: the polygon's inner faces lie at drum.radius, its
corners 0.5 % further out (r / cos(pi / 32)), 1.2 mm at r = 0.24 m: a lump rolls over a
corner with a radial jolt of that size, small beside its radius."""

WALL_THICKNESS = 0.01
"""Half-thickness of each wall box, m: 20 mm, more than a lump sinks into it at a spin (7.5 mm
at 1000 rpm, about 15 mm at 1400 rpm with load.lump_timeconst = 2 ms), so its contact stays on
the box's inner face."""

LIFTER_HALF_WIDTH = 0.012
"""Half of a lifter's tangential width, m (a 24 mm rib; production lifters are 2-5 cm wide at
the base, tapering)."""

HOLD_TIMECONST_STEPS = 2.0
"""A held lump's weld to the drum: solref time constant in physics steps (MuJoCo's stiffest
stable setting, as the stuck friction elements' in model.STUCK_TIMECONST_STEPS)."""

LUMP_RGBA = [0.95, 0.8, 0.35, 1.0]
"""A towel's yellow: the lumps stand out against the drum's grey and the tub's blue."""

DRUM_CONTACT_PRIORITY = 1
"""The drum's geoms win against a lump's (MuJoCo's geom priority): their friction (cloth on
drum) and solref apply to the pair."""

ROLLING_CONDIM = 6
"""Contact dimensions of the lumps and the drum: sliding, torsional and rolling friction. A
sphere with sliding friction alone rolls along the wall between the lifters under gravity at
any speed (issue 24: at 100 rpm, Fr 2, the 12 lumps rolled 41-135 deg to and fro between lifters and
the measured unbalance swung 0.05-0.67 kg m); a wet lump flattened on the wall does not
(``load.lump_rolling_friction``)."""

TORSIONAL_FRICTION_M = 0.005
"""Torsional friction of a lump's contact, m (MuJoCo's default): spin about the normal."""


def lump_centre_radius(params: MachineParams) -> float:
    """Radius of a lump's centre pressed to the wall (the middle of a wall face), m."""
    return params.drum.radius - params.load.lump_radius


def lifter_angles(params: MachineParams) -> np.ndarray:
    """Each lifter's angle in the drum frame (from +y towards +z), rad: evenly spaced, none at
    the bottom at home (the heap lies between two of them)."""
    n = params.drum.lifter_count
    return -math.pi / 2 + math.pi / max(n, 1) + 2 * math.pi * np.arange(n) / max(n, 1)


def lifter_face_tilt(params: MachineParams) -> float:
    """The angle (rad) between a lifter's line and the centre of a lump it carries on the wall:
    each plate's face is parallel to that lump's radial line (apply_laundry)."""
    centre = lump_centre_radius(params)
    return math.asin(min(1.0, params.load.lump_radius / centre)) + math.asin(LIFTER_HALF_WIDTH / centre)


def check_laundry(params: MachineParams) -> None:
    """Raise :class:`InputError` for a laundry load that does not fit its drum."""
    load, drum = params.load, params.drum
    if drum.lifter_height >= drum.radius - 0.01:
        raise InputError(
            "drum.lifter_height", drum.lifter_height, f"< {drum.radius - 0.01:g} m (the drum's radius)"
        )
    if 2 * load.lump_radius >= min(drum.radius, 2 * drum.half_length):
        raise InputError(
            "load.lump_radius",
            load.lump_radius,
            f"< {min(drum.radius, 2 * drum.half_length) / 2:g} m (a lump that fits in the drum)",
        )
    timeconst = 2.0 * params.physics.timestep
    if load.lump_timeconst < timeconst:
        raise InputError(
            "load.lump_timeconst",
            load.lump_timeconst,
            f">= 2 x physics.timestep = {timeconst:g} s (MuJoCo's stability rule)",
        )


def start_positions(params: MachineParams) -> np.ndarray:
    """The lumps' centres at the start (lump_count, 3), drum frame, m: a heap on the drum's
    floor, the lowest of a set of places 2.05 r apart (rings about the axis, each ring's first
    place in the middle of a pocket between two lifters, layers 2.05 r apart along it) that
    keep clear of the wall and the lifters, each jittered by up to 0.05 r
    (``load.lump_seed``). The build settles the heap under gravity
    (:func:`washsim3d.machine.model.build_model`: the home keyframe)."""
    load, drum = params.load, params.drum
    r, n = load.lump_radius, load.lump_count
    spacing, reach = 2.05 * r, drum.radius - 1.02 * r
    xs = np.arange(-drum.half_length + 1.05 * r, drum.half_length - 1.05 * r + 1e-12, spacing)
    xs = xs - xs.mean() if xs.size else np.zeros(1)
    angles = lifter_angles(params)
    offset = angles[0] + math.pi / len(angles) if len(angles) else -math.pi / 2
    places, rho = [], reach
    while rho >= spacing / 2:  # rings inwards; each place a chord of >= spacing from the next
        count = int(math.pi / math.asin(min(1.0, spacing / (2 * rho))))
        places += [(rho, offset + 2 * math.pi * j / count) for j in range(count)]
        rho -= spacing
    if rho >= 0:  # the axis, where the innermost ring (at rho + spacing) leaves room for it
        places.append((0.0, 0.0))
    yz = np.array([(p * math.cos(a), p * math.sin(a)) for p, a in places])
    points = np.array([(x, y, z) for y, z in yz for x in xs])
    clear = np.ones(len(points), dtype=bool)
    inner = drum.radius - drum.lifter_height
    for a in angles:  # the distance from each point to the lifter's radial segment (y, z)
        u = np.array([math.cos(a), math.sin(a)])
        along = np.clip(points[:, 1:] @ u, inner, drum.radius)
        gap = np.linalg.norm(points[:, 1:] - along[:, None] * u, axis=1)
        clear &= gap > r + LIFTER_HALF_WIDTH / 2  # touching at most: the settle parts them
    points = points[clear]
    if len(points) < n:
        raise InputError(
            "load.lump_count",
            n,
            f"at most {len(points)} lumps of radius {r:g} m in this drum (or a smaller load.lump_radius)",
        )
    rng = np.random.default_rng(load.lump_seed)
    # lowest first; ties (one level) in the seed's order
    order = np.lexsort((rng.permutation(len(points)), np.round(points[:, 2], 9)))
    chosen = points[order[:n]]
    return chosen + rng.uniform(-0.05 * r, 0.05 * r, size=chosen.shape)


def apply_laundry(spec: mujoco.MjSpec, params: MachineParams) -> None:
    """Add the drum's collision geoms and the lumps to ``spec`` (a laundry load only)."""
    check_laundry(params)
    load, drum = params.load, params.drum
    # the lumps stand for the balanced shell and the point mass: their bodies stay (massless,
    # model._apply_values), their geoms go, so neither the view nor a contact sees them
    spec.delete(spec.geom(names.LAUNDRY_SHELL))
    spec.delete(spec.geom(names.UNBALANCE_GEOM))
    solref = [load.lump_timeconst, load.lump_dampratio]
    contact = {
        "contype": LUMP_BIT,
        "conaffinity": 0,
        "condim": ROLLING_CONDIM,
        "priority": DRUM_CONTACT_PRIORITY,
        "friction": [load.cloth_drum_friction, TORSIONAL_FRICTION_M, load.lump_rolling_friction],
        "solref": solref,
        "mass": 0.0,
        "group": 3,
    }
    body = spec.body(names.DRUM)
    radius, half, t = drum.radius, drum.half_length, WALL_THICKNESS
    chord = radius * math.tan(math.pi / WALL_SEGMENTS) + t  # overlapping corners: no gaps
    for k in range(WALL_SEGMENTS):
        a = 2 * math.pi * k / WALL_SEGMENTS
        body.add_geom(
            name=names.drum_wall(k),
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half + t, t, chord],
            pos=[0.0, (radius + t) * math.cos(a), (radius + t) * math.sin(a)],
            quat=[math.cos(a / 2), math.sin(a / 2), 0.0, 0.0],  # local y radial, z tangential
            rgba=[0.7, 0.7, 0.75, 0.2],
            **contact,
        )
    for name, x in ((names.DRUM_BACK, -half - t), (names.DRUM_DOOR, half + t)):
        body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[t, radius + t, radius + t],
            pos=[x, 0.0, 0.0],
            rgba=[0.7, 0.7, 0.75, 0.2],
            **contact,
        )
    h, r_l = drum.lifter_height, load.lump_radius
    # Each lifter is two plates, one per turning direction, each face tilted so that it is
    # parallel to the radial line through the centre of a lump resting on the wall against it:
    # the face pushes such a lump tangentially, as a lifter carrying a lump does (its radial
    # push would hold the lump on the wall past cos phi = Fr). At the lump's centre the faces
    # stand LIFTER_HALF_WIDTH either side of the lifter's line and the plates (each half that
    # thick) meet on it; tilted both ways they cross there (an X, so that neither plate stands
    # proud of the other's face: 6 mm apart at the wall for the default lump, no slot a lump
    # enters).
    plate, tilt = LIFTER_HALF_WIDTH / 2, lifter_face_tilt(params)
    for k, a in enumerate(lifter_angles(params)):
        for face, side in (("fore", 1.0), ("aft", -1.0)):
            b_ = a + side * tilt  # the radial line of the lump this face carries
            radial = np.array([math.cos(b_), math.sin(b_)])
            tangent = np.array([-math.sin(b_), math.cos(b_)])
            yz = (radius - h / 2) * radial - side * (r_l + plate) * tangent
            body.add_geom(
                name=names.drum_lifter(k, face),
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[half, h / 2, plate],
                pos=[0.0, yz[0], yz[1]],
                quat=[math.cos(b_ / 2), math.sin(b_ / 2), 0.0, 0.0],
                rgba=[0.55, 0.55, 0.6, 1.0],
                **{**contact, "group": 2},
            )
    origin = np.array([params.tub.center_x, 0.0, params.tub.center_z])  # the drum axis at home
    r, m = load.lump_radius, load.lump_mass
    inertia = 0.4 * m * r * r  # a solid sphere
    for i, p in enumerate(start_positions(params)):
        lump = spec.worldbody.add_body(name=names.lump(i), pos=origin + p)
        lump.add_freejoint(name=names.lump_joint(i))
        lump.add_geom(
            name=names.lump_geom(i),
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[r, 0, 0],
            mass=m,
            contype=LUMP_BIT,
            conaffinity=LUMP_BIT | HELD_BIT,
            condim=ROLLING_CONDIM,
            friction=[load.cloth_cloth_friction, TORSIONAL_FRICTION_M, load.lump_rolling_friction],
            solref=solref,
            rgba=LUMP_RGBA,
            group=2,
        )
        # the hold (issue 24 item 3): a weld to the drum, off until a lump has stayed on the wall
        spec.add_equality(
            name=names.lump_hold(i),
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=names.lump(i),
            name2=names.DRUM,
            active=False,
            solref=[HOLD_TIMECONST_STEPS * params.physics.timestep, 1.0],
        )
        lump.explicitinertial = True  # its centre at the body's origin (the spec's ipos is not)
        lump.mass = m
        lump.ipos = [0.0, 0.0, 0.0]
        lump.iquat = [1.0, 0.0, 0.0, 0.0]
        lump.inertia = [inertia, inertia, inertia]


def lump_bodies(model: mujoco.MjModel) -> list[int]:
    """Body ids of the model's lumps, in order (none for a point load)."""
    out = []
    while (b := mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.lump(len(out)))) >= 0:
        out.append(b)
    return out


def unbalance_of_points(
    masses: np.ndarray, points: np.ndarray, drum_pos: np.ndarray, drum_quat: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The unbalance of point masses about the drum axis: (moment (..., ) kg m, axial position
    (..., ) m).

    ``masses`` (k,) kg; ``points`` (..., k, 3) world positions, m; ``drum_pos`` (..., 3) and
    ``drum_quat`` (..., 4, w first): the drum body's world pose (its x axis the drum axis).
    The static unbalance is U = sum m_i rho_i (rho_i: each point's offset from the axis,
    perpendicular to it), the moment |U|; its axial position is that of the resultant,
    x_U = sum m_i x_i (rho_i . U) / |U|^2 (a point mass's own x; 0 where U = 0). Positions
    are in the drum frame: x from the drum's centre towards the door.
    """
    conj = np.asarray(drum_quat, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])
    offset = np.asarray(points, dtype=float) - np.asarray(drum_pos, dtype=float)[..., None, :]
    local = quat_rotate(conj[..., None, :], offset)  # drum frame
    m = np.asarray(masses, dtype=float)
    rho = local[..., 1:]
    u = (m[:, None] * rho).sum(axis=-2)
    moment = np.linalg.norm(u, axis=-1)
    along = (m * local[..., 0] * (rho * u[..., None, :]).sum(axis=-1)).sum(axis=-1)
    axial = np.divide(along, moment**2, out=np.zeros_like(moment), where=moment > 1e-12)
    return moment, axial
