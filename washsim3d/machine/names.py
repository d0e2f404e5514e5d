"""Every MJCF element name the code uses, in one place (names follow ``<part>_<role>``)."""

from __future__ import annotations

from pathlib import Path

import mujoco

from washsim3d.errors import InputError

# package data: washsim3d/mjcf links to the top-level mjcf/ (installed as files, pyproject.toml)
MJCF_DIR = (Path(__file__).resolve().parents[1] / "mjcf" / "washer").resolve()
SCENE_XML = MJCF_DIR / "scene.xml"

# Bodies
CABINET = "cabinet"
TUB = "tub"
DRUM = "drum"
LAUNDRY = "laundry"
UNBALANCE = "unbalance"
POSE_BODIES = ("cabinet", "tub", "drum", "unbalance")
"""Bodies whose world poses a trajectory records (for the 3D view)."""

# Joints
CABINET_FREE = "cabinet_free"
TUB_SLIDES = ("tub_x", "tub_y", "tub_z")
TUB_ROT = "tub_rot"
DRUM_SPIN = "drum_spin"

# Geoms
FLOOR = "floor"
FEET = ("foot_front_left", "foot_front_right", "foot_rear_left", "foot_rear_right")
"""The feet's sphere geoms (the contact sensors' geoms). Each sits on its own pad body, a
child of the cabinet on a vertical slide joint (the rubber's spring and damper)."""


def foot_pad(foot: str) -> str:
    """The body of a foot: the pad under its rubber spring (a child of the cabinet)."""
    return f"{foot}_pad"


def foot_joint(foot: str) -> str:
    """The foot pad's vertical slide joint (its stiffness and damping: the rubber's)."""
    return f"{foot}_slide"


TUB_SHELL = "tub_shell"
TUB_COUNTERWEIGHT_FRONT = "tub_counterweight_front"
TUB_COUNTERWEIGHT_TOP = "tub_counterweight_top"
DRUM_SHELL = "drum_shell"
WALLS = ("cabinet_back", "cabinet_front", "cabinet_left", "cabinet_right", "cabinet_top", "cabinet_base")
"""The cabinet's panels the tub can strike (box geoms; the front panel holds the door)."""

# Bumpers: sphere pads on bodies welded to the tub, each facing one wall
# (washsim3d.machine.geometry.bumper_layout places them). Order: the MJCF's, so their joints are
# consecutive in qpos and qvel.
BUMPERS = (
    *(f"bumper_back_{i}" for i in range(8)),
    *(f"bumper_front_{i}" for i in range(8)),
    "bumper_left_rear",
    "bumper_left_front",
    "bumper_right_rear",
    "bumper_right_front",
    *(f"bumper_top_{i}" for i in range(4)),
    "bumper_base",
)


def bumper_wall(bumper: str) -> str:
    """The wall geom a bumper faces (and is paired with)."""
    return "cabinet_" + bumper.split("_")[1]


def bumper_pad(bumper: str) -> str:
    return f"{bumper}_pad"


def bumper_pair(bumper: str) -> str:
    return f"{bumper}_pair"


def bumper_stop(bumper: str) -> str:
    """The bumper's solid stop: a geom on the tub body where the pad is fully compressed."""
    return f"{bumper}_stop"


def bumper_stop_pair(bumper: str) -> str:
    return f"{bumper}_stop_pair"


def bumper_pad_force(bumper: str) -> str:
    """The contact sensor of the pad on its wall: force (contact frame, N) and depth (m)."""
    return f"{bumper}_pad_force"


def bumper_stop_force(bumper: str) -> str:
    """The contact sensor of the stop's force on its wall (net, world frame, N)."""
    return f"{bumper}_stop_force"


LAUNDRY_SHELL = "laundry_shell"
UNBALANCE_GEOM = "unbalance_mass"

# The laundry model (load.model = "laundry", washsim3d.machine.laundry): lumps, each a free
# body of the world, and the drum's collision geoms (none of them in the MJCF file).
DRUM_BACK = "drum_back"
DRUM_DOOR = "drum_door"


def lump(index: int) -> str:
    """The body of laundry lump ``index`` (a child of the world on a free joint)."""
    return f"laundry_lump_{index}"


def lump_joint(index: int) -> str:
    return f"laundry_lump_{index}_free"


def lump_geom(index: int) -> str:
    return f"laundry_lump_{index}_sphere"


def lump_hold(index: int) -> str:
    """The weld equality that holds lump ``index`` to the drum (off unless held)."""
    return f"laundry_lump_{index}_hold"


def is_lump(body: str) -> bool:
    """Whether ``body`` is a laundry lump's."""
    return body.startswith("laundry_lump_")


def drum_wall(index: int) -> str:
    """Box ``index`` of the drum's collision wall (a polygon around its radius)."""
    return f"drum_wall_{index}"


def drum_lifter(index: int, face: str) -> str:
    """One of lifter ``index``'s two plates (``face`` "fore" or "aft": the face that carries
    the lumps when the drum turns forwards or backwards)."""
    return f"drum_lifter_{index}_{face}"


# Tendons (force elements) and their anchor sites: (cabinet side, tub side)
SPRINGS = ("spring_front_left", "spring_front_right", "spring_rear_left", "spring_rear_right")
DAMPERS = ("damper_left", "damper_right")
BELLOWS_RADIAL = ("bellows_top", "bellows_bottom", "bellows_left", "bellows_right")
BELLOWS_TANGENTIAL = (
    "bellows_upper_left",
    "bellows_upper_right",
    "bellows_lower_right",
    "bellows_lower_left",
)
"""The gasket's tangential elements at ring angles 45, 135, 225, 315 deg (from +y towards +z),
alternately anticlockwise and clockwise (they give torsion about the drum axis)."""
BELLOWS = (*BELLOWS_RADIAL, *BELLOWS_TANGENTIAL)
# Optional elements, built only where their parameters do something (not in the MJCF file):
# the lateral friction damper on the tub's right, and the horizontal springs that stand for
# the struts' angular mount stiffness (front and rear act along y, left and right along x).
SIDE_DAMPER = "side_damper"
STRUT_MOUNTS = ("strut_mount_front", "strut_mount_rear", "strut_mount_left", "strut_mount_right")
OPTIONAL_ELEMENTS = (SIDE_DAMPER, *STRUT_MOUNTS)


def spring_sites(spring: str) -> tuple[str, str]:
    return f"{spring}_top", f"{spring}_tub"


def damper_sites(damper: str) -> tuple[str, str]:
    return f"{damper}_base", f"{damper}_tub"


def bellows_sites(element: str) -> tuple[str, str]:
    return f"{element}_panel", f"{element}_tub"


def optional_sites(element: str) -> tuple[str, str]:
    return f"{element}_cabinet", f"{element}_tub"


def damper_bush(damper: str) -> str:
    """The body that carries a damper's cabinet end on its rubber bushes."""
    return f"{damper}_bush"


def damper_bush_joint(damper: str) -> str:
    """The slide joint of a damper's bushes (along the damper's axis)."""
    return f"{damper}_bush_slide"


def damper_sleeve(damper: str) -> str:
    """The body that carries a friction damper's sleeve in its free stroke."""
    return f"{damper}_sleeve"


def damper_free_stroke_joint(damper: str) -> str:
    """The limited slide joint of a friction damper's free stroke (along the damper's axis)."""
    return f"{damper}_free_stroke"


def element_sites(element: str) -> tuple[str, str]:
    """(cabinet site, tub site) of any suspension element of SPRINGS, DAMPERS, BELLOWS or
    OPTIONAL_ELEMENTS."""
    if element in SPRINGS:
        return spring_sites(element)
    if element in DAMPERS:
        return damper_sites(element)
    if element in BELLOWS:
        return bellows_sites(element)
    if element in OPTIONAL_ELEMENTS:
        return optional_sites(element)
    raise InputError("element", element, "a name of names.SPRINGS, DAMPERS, BELLOWS or OPTIONAL_ELEMENTS")


# Actuators
DRUM_MOTOR = "drum_motor"
DRUM_SERVO = "drum_servo"
DAMPER_FORCES = ("damper_left_force", "damper_right_force")

# Sensors
TUB_ACCEL = "tub_accel"
DRUM_SPEED = "drum_speed"
FOOT_FORCES = tuple(f"{foot}_force" for foot in FEET)

HOME_KEY = "home"


def has_sensor(model: mujoco.MjModel, name: str) -> bool:
    """Whether the compiled ``model`` has a sensor named ``name``."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name) >= 0


def has_joint(model: mujoco.MjModel, name: str) -> bool:
    """Whether the compiled ``model`` has a joint named ``name`` (constraints delete some)."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0
