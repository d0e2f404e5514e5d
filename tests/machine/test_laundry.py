"""The laundry load (issue 24): lumps in a drum with lifters, their regimes and their unbalance.

The physics tests build the machine by the same builder (build_model) with the cabinet fixed and
the tub welded to it (Constraints: no tub joints), the drum held at a speed by its servo: a
drum and its lumps, nothing else moving.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from washsim3d.errors import InputError
from washsim3d.machine import laundry, names
from washsim3d.machine.model import Constraints, build_model
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.machine.params import LoadParams, MachineParams
from washsim3d.quantities import override
from washsim3d.sim.laundry_hold import LaundryHold
from washsim3d.sim.simulation import Simulation

STEP = 0.00025  # the walk's physics step (docs/topics/physics-step.md)
DRUM_ONLY = Constraints(cabinet_fixed=True, tub_dofs=())


def laundry_params(changes: dict) -> MachineParams:
    return override(thesis_2002(), {"load.model": "laundry", "physics.timestep": STEP, **changes})


def lump_wall_force(model: mujoco.MjModel, data: mujoco.MjData, lump: int, wall: set[int]) -> float:
    """Normal force of the drum's wall boxes on lump geom ``lump`` now, N (lifters excluded)."""
    total, force = 0.0, np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        if {int(c.geom1), int(c.geom2)} & wall and lump in (c.geom1, c.geom2):
            mujoco.mj_contactForce(model, data, i, force)
            total += force[0]
    return total


def omega_for(froude: float, radius: float, gravity: float) -> float:
    """Drum speed (rad/s) at Froude number Fr = w^2 r / g at radius r."""
    return math.sqrt(froude * gravity / radius)


# --- a lump leaves the wall where the normal force vanishes ---------------------------------------
@pytest.fixture(scope="module")
def one_lump() -> tuple[mujoco.MjModel, MachineParams]:
    # A small lump on smooth surfaces (cloth-drum friction 0), lifters taller than its radius,
    # so that the lifter's face carries it tangentially and the wall holds it radially: the
    # two forces the reference's balance has (a rough lifter would add a radial friction force).
    params = laundry_params(
        {
            "load.lump_count": 1,
            "load.lump_radius": 0.03,
            "load.cloth_drum_friction": 0.0,
            "drum.lifter_height": 0.05,
        }
    )
    return build_model(params, constraints=DRUM_ONLY), params


@pytest.mark.parametrize("froude", [0.3, 0.5, 0.7])
def test_lump_leaves_the_wall_where_its_normal_force_vanishes(one_lump, froude):
    # Reference: a lump carried round at w on radius r presses on the wall with
    # N = m (w^2 r - g cos phi) (phi from the top), which vanishes at cos phi = Fr = w^2 r / g
    # (REFERENCES.md, rotating drum regimes). Tolerance 2 deg: the soft contact (time constant
    # 2 ms) lets go over about one time constant, w tau = 0.3-0.5 deg at these speeds, and the
    # polygonal wall moves the lump's radius by up to 0.5 % (laundry.WALL_SEGMENTS), 0.3 deg of
    # arccos at Fr = 0.7; the first step with no wall force is taken, w dt < 0.02 deg.
    model, params = one_lump
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    g = params.physics.gravity
    w = omega_for(froude, laundry.lump_centre_radius(params), g)
    data.ctrl[model.actuator(names.DRUM_SERVO).id] = w
    data.qvel[model.joint(names.DRUM_SPIN).dofadr[0]] = w
    mujoco.mj_forward(model, data)
    lump_geom = model.geom(names.lump_geom(0)).id
    lump_body = model.body(names.lump(0)).id
    wall = {model.geom(names.drum_wall(k)).id for k in range(laundry.WALL_SEGMENTS)}
    axis = data.xpos[model.body(names.DRUM).id].copy()
    carried_radii, left_at = [], None
    for _ in range(int(3.0 / STEP)):
        mujoco.mj_step(model, data)
        y, z = data.xpos[lump_body][1] - axis[1], data.xpos[lump_body][2] - axis[2]
        phi = math.degrees(math.atan2(y, z))  # from the top, > 0 on the rising side (+y)
        on_wall = lump_wall_force(model, data, lump_geom, wall) > 0.0
        if 100.0 < phi < 150.0 and on_wall:  # carried up the rising side by its lifter
            carried_radii.append(math.hypot(y, z))
        if carried_radii and phi < 100.0 and not on_wall:
            left_at = phi
            break
    assert carried_radii, "the lifter never carried the lump up the rising side"
    assert left_at is not None, "the lump never left the wall"
    measured_froude = w * w * float(np.median(carried_radii)) / g
    expected = math.degrees(math.acos(measured_froude))
    assert abs(left_at - expected) < 2.0, (froude, left_at, expected)


# --- the regimes: on the wall from Fr = 1, tumbling below -----------------------------------------
POCKETS = 6
"""Lifters in the regime test: each pocket between two of them holds one lump of radius
POCKET_LUMP_RADIUS, from one lifter's face to the next one's with 0.1 mm to spare, so the
lifters carry every lump round with the drum (a lump on its own: no neighbour props it up as
an arch does). With more play a lump crosses it past the top, where gravity turns from
pressing it on its lifter to pressing it on the next, and the knock on that face lifts it off
the wall for a millisecond (0.4 mm of play: 5 of 1850 looks at Fr = 1.05)."""
POCKET_LUMP_RADIUS = 0.0729


@pytest.fixture(scope="module")
def pockets() -> tuple[mujoco.MjModel, MachineParams]:
    # smooth cloth on drum (friction 0): the lifters' faces push only tangentially, so only the
    # wall holds a lump up (a rough face would hold it by friction past the reference's angle)
    params = laundry_params(
        {
            "load.lump_count": POCKETS,
            "load.lump_radius": POCKET_LUMP_RADIUS,
            "load.cloth_drum_friction": 0.0,
            "drum.lifter_count": POCKETS,
            "drum.lifter_height": 0.08,  # above the lumps' centres: their faces carry them
        }
    )
    return build_model(params, constraints=DRUM_ONLY), params


EVERY = 4
"""The regime test looks at every 4th step (1 ms: w dt = 0.4 deg at Fr = 1, inside its 2 deg)."""
SETTLE_S = 0.05
"""Laid on the wall at its radius, a lump first sinks into its soft contact: the regime test
looks from 25 contact time constants on."""


def off_the_wall(model: mujoco.MjModel, params: MachineParams, froude: float) -> list[float]:
    """A lump in each pocket on the wall (one at the top), carried with the drum at Fr (at the
    lumps' radius) over two revolutions after SETTLE_S: the angles from the top (deg) at which a lump had no
    normal force from the wall, at every EVERY-th physics step."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    r = laundry.lump_centre_radius(params)
    w = omega_for(froude, r, params.physics.gravity)
    lifters = laundry.lifter_angles(params)
    face = laundry.lifter_face_tilt(params)  # a carried lump's angle ahead of its lifter
    turned = math.pi / 2 - (lifters[0] + face)  # the first lifter's lump at the top
    data.ctrl[model.actuator(names.DRUM_SERVO).id] = w
    data.qvel[model.joint(names.DRUM_SPIN).dofadr[0]] = w
    data.qpos[model.joint(names.DRUM_SPIN).qposadr[0]] = turned
    mujoco.mj_forward(model, data)
    axis = data.xpos[model.body(names.DRUM).id].copy()
    lumps = laundry.lump_bodies(model)
    for i in range(len(lumps)):
        a = lifters[i] + face + turned  # from +y towards +z
        q = model.joint(names.lump_joint(i)).qposadr[0]
        v = model.joint(names.lump_joint(i)).dofadr[0]
        data.qpos[q : q + 7] = [axis[0], r * math.cos(a), axis[2] + r * math.sin(a), 1, 0, 0, 0]
        data.qvel[v : v + 6] = [0.0, -w * r * math.sin(a), w * r * math.cos(a), w, 0.0, 0.0]
    mujoco.mj_forward(model, data)
    geoms = [model.geom(names.lump_geom(i)).id for i in range(len(lumps))]
    wall = {model.geom(names.drum_wall(k)).id for k in range(laundry.WALL_SEGMENTS)}
    off = []
    mujoco.mj_step(model, data, int(SETTLE_S / STEP))
    for _ in range(int(2 * 2 * math.pi / w / STEP / EVERY)):
        mujoco.mj_step(model, data, EVERY)
        for body, geom in zip(lumps, geoms, strict=True):
            if lump_wall_force(model, data, geom, wall) <= 0.0:
                y, z = data.xpos[body][1] - axis[1], data.xpos[body][2] - axis[2]
                off.append(math.degrees(math.atan2(y, z)))
    return off


def test_each_lump_fits_its_pocket(pockets):
    # the regime test's lumps start clear of the next lifter's face, with at most 0.2 mm to spare
    _, params = pockets
    r = laundry.lump_centre_radius(params)
    spare = (2 * math.pi / POCKETS - 2 * laundry.lifter_face_tilt(params)) * r
    assert 0.0 < spare < 0.0002, spare


def test_a_load_stays_on_the_wall_from_froude_one_and_leaves_it_below(pockets):
    # Reference: a lump carried round by its lifter presses on the wall with
    # N = m (w^2 r - g cos phi) >= m g (Fr - 1): > 0 over the whole revolution for Fr > 1, and
    # for Fr < 1 it vanishes at phi = arccos(Fr) before the top, where the lump leaves the wall
    # (REFERENCES.md, rotating drum regimes). Within 5 %: at Fr = 1.05 no lump loses the wall at
    # any step of two revolutions; at Fr = 0.95 they leave it at arccos(0.95) = 18.2 deg before
    # the top (2 deg: as in the single lump's test, the soft contact letting go), and off it
    # only in the upper half (they land again past the top, their flight carried on by the
    # pocket's faces).
    model, params = pockets
    assert off_the_wall(model, params, 1.05) == []
    off = off_the_wall(model, params, 0.95)
    assert off, "no lump left the wall below Fr = 1"
    assert abs(max(off) - math.degrees(math.acos(0.95))) < 2.0, max(off)
    assert min(off) > -90.0, min(off)


def test_below_froude_one_a_lump_carried_up_falls_across_the_drum(one_lump):
    # Tumbling (cataracting, REFERENCES.md: below Fr = 1 the load is carried up and falls):
    # the lump that left the wall at arccos(0.3) = 72.5 deg (test above) falls across the
    # drum, its centre within half the drum's radius of the axis in its first revolution. No
    # closed form: its lifter still pushes it as it slides off (a free flight from the wall
    # would pass 0.148 m from the axis); the bound says "across", against a lump still carried
    # (0.21 m) or one that only lets go of the wall (2 mm, test above).
    model, params = one_lump
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    w = omega_for(0.3, laundry.lump_centre_radius(params), params.physics.gravity)
    data.ctrl[model.actuator(names.DRUM_SERVO).id] = w
    data.qvel[model.joint(names.DRUM_SPIN).dofadr[0]] = w
    mujoco.mj_forward(model, data)
    body = model.body(names.lump(0)).id
    axis = data.xpos[model.body(names.DRUM).id].copy()
    lowest = math.inf
    for _ in range(int(2 * math.pi / w / STEP / 10)):  # a revolution: lifted, then falls
        mujoco.mj_step(model, data, 10)
        lowest = min(lowest, math.hypot(*(data.xpos[body][1:] - axis[1:])))
    assert lowest < params.drum.radius / 2, lowest


# --- a lump on the wall does not roll (load.lump_rolling_friction) ------------------------------
ROLL_FROUDE = 2.0
ROLL_RADIUS = 0.05
ROLL_SLIDING = 1.5
"""The rolling test's lump: radius 0.05 m at Fr = 2 on a drum without lifters, with sliding
friction 1.5, far more than sliding needs (1 / sqrt(Fr^2 - 1) = 0.577), so only rolling can
move it."""


def rolling_threshold() -> float:
    """The rolling friction (m) that holds the test's lump still on the wall all the way round.

    Still on the wall at angle phi from the top (drum frame), the wall's tangential force is
    F = m g sin phi and the normal force N = m g (Fr - cos phi); the torque of F about the
    lump's centre, R F, must be met by the rolling torque. MuJoCo's elliptic cone (computation
    chapter, "Friction cones") bounds both together: (F / mu)^2 + (R F / mu_r)^2 <= N^2, so
    F / N <= (1 / mu^2 + R^2 / mu_r^2)^(-1/2); F / N is largest, 1 / sqrt(Fr^2 - 1), at
    cos phi = 1 / Fr."""
    need = 1.0 / math.sqrt(ROLL_FROUDE**2 - 1.0)
    return ROLL_RADIUS / math.sqrt(1.0 / need**2 - 1.0 / ROLL_SLIDING**2)


def turned_on_the_wall(rolling: float) -> float:
    """A lump laid on the wall at the bottom, moving with the drum at Fr = 2: how far it moved
    round the drum, in the drum's frame, over the next revolution, deg."""
    params = laundry_params(
        {
            "load.lump_count": 1,
            "load.lump_radius": ROLL_RADIUS,
            "load.cloth_drum_friction": ROLL_SLIDING,
            "load.lump_rolling_friction": rolling,
            "drum.lifter_count": 0,
        }
    )
    model = build_model(params, constraints=DRUM_ONLY)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    r = laundry.lump_centre_radius(params)
    w = omega_for(ROLL_FROUDE, r, params.physics.gravity)
    spin = model.joint(names.DRUM_SPIN)
    data.ctrl[model.actuator(names.DRUM_SERVO).id] = w
    data.qvel[spin.dofadr[0]] = w
    mujoco.mj_forward(model, data)
    axis = data.xpos[model.body(names.DRUM).id].copy()
    q, v = model.joint(names.lump_joint(0)).qposadr[0], model.joint(names.lump_joint(0)).dofadr[0]
    data.qpos[q : q + 7] = [axis[0], 0.0, axis[2] - r, 1, 0, 0, 0]  # at the bottom
    data.qvel[v : v + 6] = [0.0, w * r, 0.0, w, 0.0, 0.0]  # carried with the wall
    mujoco.mj_forward(model, data)
    body = model.body(names.lump(0)).id

    def in_drum_frame() -> float:
        y, z = data.xpos[body][1] - axis[1], data.xpos[body][2] - axis[2]
        return math.atan2(z, y) - float(data.qpos[spin.qposadr[0]])

    mujoco.mj_step(model, data, int(SETTLE_S / STEP))
    start = in_drum_frame()
    mujoco.mj_step(model, data, int(2 * math.pi / w / STEP))
    return abs(math.degrees(math.remainder(in_drum_frame() - start, 2 * math.pi)))


def test_a_lump_on_the_wall_rolls_unless_its_rolling_friction_holds_it():
    # Reference: rolling_threshold (the static balance in MuJoCo's elliptic friction cone),
    # 0.031 m here. At 1.4 x it the lump goes round with the drum: within 3 deg over a
    # revolution (the soft contact's creep under a sustained tangential load, impratio 10);
    # at 0.65 x it and at 0 it rolls down the rising wall, tens of degrees. Without rolling
    # friction a ball rolls at any speed (issue 24: the 12 lumps rolled 40-80 deg to and fro
    # between the lifters at 100 rpm), which a wet lump flattened on the wall does not.
    threshold = rolling_threshold()
    assert 0.03 < threshold < 0.032
    assert turned_on_the_wall(1.4 * threshold) < 3.0
    assert turned_on_the_wall(0.65 * threshold) > 20.0
    assert turned_on_the_wall(0.0) > 20.0
    assert LoadParams().lump_rolling_friction > threshold  # the default holds a lump at Fr 2


# --- the unbalance measured from point masses -------------------------------------------------------
def test_unbalance_of_one_point_is_its_mass_times_radius_and_its_axial_place():
    # exact: U = m rho for one point, at its own x, whatever the drum's pose (round-off)
    angle = 0.7
    quat = np.array([math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0])  # the drum turned about x
    drum = np.array([0.1, -0.2, 0.5])
    local = np.array([0.12, 0.0, -0.2])  # 0.2 m below the axis, 0.12 m towards the door
    c, s = math.cos(angle), math.sin(angle)
    world = drum + np.array([local[0], c * local[1] - s * local[2], s * local[1] + c * local[2]])
    moment, axial = laundry.unbalance_of_points(np.array([3.5]), world[None], drum, quat)
    assert moment == pytest.approx(0.7, rel=1e-12)
    assert axial == pytest.approx(0.12, rel=1e-12)


def test_unbalance_of_a_balanced_ring_is_zero_and_adds_up():
    # exact: equal masses evenly round the axis cancel; one more mass is all the unbalance
    drum, quat = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    a = 2 * math.pi * np.arange(6) / 6
    ring = np.stack([np.zeros(6), 0.2 * np.cos(a), 0.2 * np.sin(a)], axis=1)
    moment, _ = laundry.unbalance_of_points(np.full(6, 0.5), ring, drum, quat)
    assert moment == pytest.approx(0.0, abs=1e-15)
    points = np.vstack([ring, [[-0.1, 0.0, 0.15]]])
    moment, axial = laundry.unbalance_of_points(np.array([*np.full(6, 0.5), 2.0]), points, drum, quat)
    assert moment == pytest.approx(0.3, rel=1e-12)
    assert axial == pytest.approx(-0.1, rel=1e-12)


# --- the build and its inputs ------------------------------------------------------------------------
def test_a_point_load_builds_no_lumps_and_a_laundry_load_has_its_wet_mass(pockets):
    model, params = pockets
    lumps = laundry.lump_bodies(model)
    assert len(lumps) == POCKETS
    assert model.body_mass[lumps].sum() == pytest.approx(params.load.wet_mass, rel=1e-12)
    assert params.suspended_mass == pytest.approx(
        61.0 - thesis_2002().load.carried_mass + params.load.wet_mass, rel=1e-12
    )
    # the balanced shell and the point mass give way to the lumps
    assert model.body(names.UNBALANCE).mass[0] == 0.0
    point = build_model(override(thesis_2002(), {"physics.timestep": STEP}), constraints=DRUM_ONLY)
    assert laundry.lump_bodies(point) == []
    assert mujoco.mj_name2id(point, mujoco.mjtObj.mjOBJ_GEOM, names.drum_wall(0)) < 0


def test_lumps_collide_only_with_the_drum_and_each_other(pockets):
    model, _ = pockets
    lump = model.geom(names.lump_geom(0)).id
    for g in range(model.ngeom):
        if g == lump:
            continue
        meets = (model.geom_contype[g] & model.geom_conaffinity[lump]) or (
            model.geom_contype[lump] & model.geom_conaffinity[g]
        )
        name = model.geom(g).name
        mine = name.startswith(("drum_wall_", "drum_lifter_", "laundry_lump_")) or name in (
            names.DRUM_BACK,
            names.DRUM_DOOR,
        )
        assert bool(meets) == mine, name


@pytest.mark.parametrize(
    ("path", "value", "allowed"),
    [
        ("load.lump_count", -1, "from 1 to 64"),
        ("load.lump_count", 100, "from 1 to 64"),
        ("load.water_content", -0.5, "from 0 to 4"),
        ("load.model", "towels", "'point' or 'laundry'"),
        ("drum.lifter_count", -2, "from 0 to 12"),
    ],
)
def test_bad_laundry_values_name_field_value_and_range(path, value, allowed):
    with pytest.raises(InputError) as err:
        override(thesis_2002(), {path: value})
    assert err.value.field == path and err.value.value == value and allowed in err.value.allowed


def test_a_load_that_does_not_fit_or_a_contact_too_stiff_for_the_step_is_refused():
    with pytest.raises(InputError, match="load.lump_count.*at most"):
        build_model(laundry_params({"load.lump_count": 64}), constraints=DRUM_ONLY)
    with pytest.raises(InputError, match="load.lump_timeconst.*2 x physics.timestep"):
        build_model(laundry_params({"load.lump_timeconst": 0.0004}), constraints=DRUM_ONLY)


def test_without_unbalance_keeps_the_mass():
    load = LoadParams(model="laundry")
    base = load.without_unbalance()
    assert base.model == "point" and base.unbalance_mass == 0.0
    assert base.carried_mass == pytest.approx(load.carried_mass, rel=1e-12)


# --- the hold (issue 24 item 3) ------------------------------------------------------------------------
def test_a_lump_that_stayed_put_is_held_where_it_lies_and_let_go_below_froude_one(pockets):
    # The hold's contract (sim.laundry_hold): a lump put for lump_hold_after_s at Fr >= the hold's
    # is welded where it lies (it does not jump: its place in the drum's frame moves less than
    # 0.1 mm, the weld's 2-step constraint against the lump's contacts' millimetre), its contacts
    # with the drum go, and below Fr = 1 at its radius it is let go, its contacts back.
    model, params = pockets
    params = override(params, {"load.lump_hold_froude": 3.0, "load.lump_hold_after_s": 0.1})
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    r = laundry.lump_centre_radius(params)
    servo, spin = model.actuator(names.DRUM_SERVO).id, model.joint(names.DRUM_SPIN).dofadr[0]
    data.ctrl[servo] = data.qvel[spin] = omega_for(5.0, r, params.physics.gravity)
    hold = LaundryHold(model, data, params, sample_dt=40 * STEP)
    for _ in range(40):  # 0.4 s: the heap flung to the wall, put, then held
        mujoco.mj_step(model, data, 40)
        hold.on_sample()
    assert hold.held.all(), hold.summary()
    before = hold._local()
    mujoco.mj_step(model, data, 400)
    assert np.abs(hold._local() - before).max() < 1e-4
    assert all(model.geom_contype[g] == laundry.HELD_BIT for g in hold.geoms)
    data.ctrl[servo] = omega_for(0.5, r, params.physics.gravity)  # the drum slows below sticking
    for _ in range(100):
        mujoco.mj_step(model, data, 40)
        hold.on_sample()
    assert not hold.held.any() and hold.releases == POCKETS, hold.summary()
    assert all(model.geom_contype[g] == laundry.LUMP_BIT for g in hold.geoms)
    assert not data.eq_active[hold.welds].any()


def test_a_laundry_run_is_deterministic_and_steps_without_mujoco_warnings():
    # DESIGN.md's invariants for every scene: the same run twice is bit-identical, and MuJoCo
    # raises no warning (contact buffer, solver, bad qacc) while the lumps tumble
    params = laundry_params({"load.lump_count": 8})
    runs = []
    for _ in range(2):
        sim = Simulation(params, hold_rpm=40.0)
        runs.append(sim.run(0.2))
        assert all(w.number == 0 for w in sim.washer.data.warning), [
            w.number for w in sim.washer.data.warning
        ]
    for name, values in runs[0].signals.items():
        np.testing.assert_array_equal(values, runs[1][name], err_msg=name)
