"""Rigid-body geometry of the machine: rotations, the feet on the floor, the tub in the cabinet.

Pure numpy on arrays whose leading axes are samples, so the same call serves the live
state (one sample) and a whole recorded trajectory. Quaternions are MuJoCo's (w, x, y, z);
rotation vectors are axis times angle (rad).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from washsim3d.machine import names
from washsim3d.machine.params import MachineParams


def quat_rotate(q_wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4, w first); broadcasts, returns (..., 3)."""
    q = np.asarray(q_wxyz, dtype=float)
    v = np.asarray(v, dtype=float)
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_multiply(a_wxyz: np.ndarray, b_wxyz: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of (..., 4) quaternions, w first (rotation b, then a)."""
    a = np.asarray(a_wxyz, dtype=float)
    b = np.asarray(b_wxyz, dtype=float)
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    v = aw * bv + bw * av + np.cross(av, bv)
    return np.concatenate([w, v], axis=-1)


def rotvec_to_quat(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4, w first) of rotation vectors (..., 3), rad."""
    r = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(a/2)/a, with its Taylor series near 0 (no 0/0 for the rest pose)
    small = angle < 1e-3
    scale = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    return np.concatenate([np.cos(half), scale * r], axis=-1)


def foot_positions(cabinet_pos: np.ndarray, cabinet_quat: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """World positions (n, feet, 3) [m] of points fixed on the cabinet, e.g. the foot centres.

    ``cabinet_pos`` (n, 3) m and ``cabinet_quat`` (n, 4, w first): the cabinet body's world
    pose; ``offsets`` (feet, 3) or (n, feet, 3) m: each point in the cabinet body frame
    (per sample where the points move on the cabinet, e.g. on the feet's slides).
    """
    pos = np.asarray(cabinet_pos, dtype=float)
    quat = np.asarray(cabinet_quat, dtype=float)
    points = np.asarray(offsets, dtype=float)
    return np.stack([pos + quat_rotate(quat, points[..., i, :]) for i in range(points.shape[-2])], axis=1)


PANEL_HALF_THICKNESS = {"cabinet_top": 0.01, "cabinet_base": 0.01}
"""m: half thickness of each cabinet panel box (the top frame and the base plate; 5 mm
for the others: WALL_HALF_THICKNESS)."""
WALL_HALF_THICKNESS = 0.005

# each wall's inward normal in the cabinet frame: (axis, sign); the tub strikes a wall
# moving along -sign on that axis
WALL_NORMALS = {
    "cabinet_back": (0, 1.0),
    "cabinet_front": (0, -1.0),
    "cabinet_left": (1, -1.0),
    "cabinet_right": (1, 1.0),
    "cabinet_top": (2, -1.0),
    "cabinet_base": (2, 1.0),
}


def cabinet_walls(params: MachineParams) -> dict[str, tuple[list[float], list[float]]]:
    """(half sizes, centre) of each wall box of names.WALLS, cabinet frame, m."""
    c = params.cabinet
    hx, hy = c.depth / 2, c.width / 2
    zc = c.height / 2 + c.foot_radius
    hz = c.height / 2 - c.foot_radius
    w, p = WALL_HALF_THICKNESS, PANEL_HALF_THICKNESS
    return {
        "cabinet_back": ([w, hy, hz], [-hx, 0.0, zc]),
        "cabinet_front": ([w, hy, hz], [hx, 0.0, zc]),
        "cabinet_left": ([hx, w, hz], [0.0, hy, zc]),
        "cabinet_right": ([hx, w, hz], [0.0, -hy, zc]),
        "cabinet_top": ([hx, hy, p["cabinet_top"]], [0.0, 0.0, c.height]),
        "cabinet_base": ([hx, hy, p["cabinet_base"]], [0.0, 0.0, 2.5 * c.foot_radius]),
    }


def wall_inner_faces(params: MachineParams) -> dict[str, tuple[int, float, float]]:
    """(axis, inward sign, coordinate of the inner face) of each wall, cabinet frame, m.

    A point p is inside a wall's face where sign * (p[axis] - face) >= 0.
    """
    out = {}
    for name, (size, pos) in cabinet_walls(params).items():
        axis, sign = WALL_NORMALS[name]
        out[name] = (axis, sign, pos[axis] + sign * size[axis])
    return out


def bumper_layout(params: MachineParams) -> dict[str, dict[str, np.ndarray]]:
    """Where each bumper of names.BUMPERS sits, tub frame: ``point`` (3,) m, the spot of
    the tub's outline it guards; ``normal`` (3,), its outward axis (towards its wall);
    ``centre`` (3,) m, its sphere's centre at rest, so that the pad stands ``thickness``
    proud of that spot; ``guard`` (3,) m, the point of the tub's outline (:func:`tub_outline`)
    next to it that its solid stop holds off the wall (the rim's or the block's corner:
    under tilt it leads the pad's spot). Rims: eight on the rear and eight on the front rim
    (every 45 deg: under tilt a rim leads between its stops by R theta (1 - cos 22.5 deg)),
    one near each rim at either side; one at each corner of the top counterweight, one under
    the tub."""
    t, b = params.tub, params.bumpers
    inset = t.radius - b.radius  # on the rims, inside the cylinder's radius
    spots: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for count, x, normal in ((8, t.rear_x, -1.0), (8, t.front_x, 1.0)):
        for i in range(count):
            c, s = math.cos(2 * math.pi * i / count), math.sin(2 * math.pi * i / count)
            spots.append(
                (
                    np.array([x, inset * c, inset * s]),
                    np.array([normal, 0, 0]),
                    np.array([x, t.radius * c, t.radius * s]),
                )
            )
    for side in (1.0, -1.0):
        # half a radius in from each rim: near enough to guard the rim's corner under yaw
        for x, rim in ((t.rear_x + b.radius / 2, t.rear_x), (t.front_x - b.radius / 2, t.front_x)):
            spots.append(
                (
                    np.array([x, side * t.radius, 0.0]),
                    np.array([0.0, side, 0.0]),
                    np.array([rim, side * t.radius, 0.0]),
                )
            )
    hx, hy, hz = t.counterweight_top_half_size
    top = t.counterweight_top_z + hz
    for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):  # its corners: roll and pitch raise them
        corner = [sx * (hx - b.radius), sy * (hy - b.radius), top]
        spots.append((np.array(corner), np.array([0.0, 0.0, 1.0]), np.array([sx * hx, sy * hy, top])))
    under = np.array([0.0, 0.0, -t.radius])
    spots.append((under, np.array([0.0, 0.0, -1.0]), under))
    return {
        name: {"point": p, "normal": n, "centre": p + (b.thickness - b.radius) * n, "guard": g}
        for name, (p, n, g) in zip(names.BUMPERS, spots, strict=True)
    }


def bumper_free_clearance(params: MachineParams) -> dict[str, float]:
    """Gap between each bumper's pad and its wall's inner face at rest, m (the tub at home):
    the geometry's clearance at the bumper's spot less the pad's thickness."""
    faces = wall_inner_faces(params)
    centre = np.array([params.tub.center_x, 0.0, params.tub.center_z])
    out = {}
    for name, spot in bumper_layout(params).items():
        axis, sign, face = faces[names.bumper_wall(name)]
        tip = centre + spot["centre"] + params.bumpers.radius * spot["normal"]
        out[name] = float(sign * (tip[axis] - face))
    return out


def tub_outline(params: MachineParams, *, points: int = 24) -> np.ndarray:
    """Points of the tub's outline, tub frame, (k, 3) m: ``points`` on each rim circle and
    the four top corners of the top counterweight (the tub's highest part)."""
    t = params.tub
    angles = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
    rims = [
        np.column_stack([np.full(points, x), t.radius * np.cos(angles), t.radius * np.sin(angles)])
        for x in (t.rear_x, t.front_x)
    ]
    hx, hy, hz = t.counterweight_top_half_size
    top = t.counterweight_top_z + hz
    corners = np.array([[sx * hx, sy * hy, top] for sx in (-1, 1) for sy in (-1, 1)])
    return np.concatenate([*rims, corners])


def wall_clearances(
    trajectory: Mapping[str, np.ndarray], params: MachineParams, *, points: int = 24
) -> np.ndarray:
    """Smallest distance from the tub's outline to each wall's inner face, (n, walls) m in
    names.WALLS order (< 0: the tub is beyond the face).

    The outline (:func:`tub_outline`) is moved by the recorded ``tub_displacement_m``
    (n, 3) and ``tub_rotation_rad`` (n, 3) relative to the cabinet (any mapping with those
    signals: a Trajectory, or one live sample).
    """
    outline = tub_outline(params, points=points)
    centre = np.array([params.tub.center_x, 0.0, params.tub.center_z]) + np.asarray(
        trajectory["tub_displacement_m"], dtype=float
    )
    quat = rotvec_to_quat(trajectory["tub_rotation_rad"])
    world = centre[:, None, :] + quat_rotate(quat[:, None, :], outline[None, :, :])  # (n, k, 3)
    axes, signs, faces = _wall_faces_arrays(params)
    return (signs * (world[:, :, axes] - faces)).min(axis=1)


def _wall_faces_arrays(params: MachineParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`wall_inner_faces` as arrays in names.WALLS order: (axes, signs, faces)."""
    faces = wall_inner_faces(params)
    return tuple(np.array([faces[w][i] for w in names.WALLS]) for i in range(3))  # type: ignore[return-value]


class WallClearances:
    """:func:`wall_clearances` of one sample at a time, for the live watchdog: the outline
    and the faces computed once, the rotation as a matrix (the general function's per-call
    setup cost about 0.4 ms a sample, 2.9 s of a 68 s ensemble case)."""

    def __init__(self, params: MachineParams, *, points: int = 24) -> None:
        self.outline = tub_outline(params, points=points)
        self.centre = np.array([params.tub.center_x, 0.0, params.tub.center_z])
        self.axes, self.signs, self.faces = _wall_faces_arrays(params)
        self._rot = np.empty(9)

    def __call__(self, displacement: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
        """(walls,) m: the outline's smallest distance to each inner face (< 0: beyond it),
        the tub moved by ``displacement`` (3,) m and turned by ``quaternion`` (4,), w first."""
        rot = self._rot
        mujoco.mju_quat2Mat(rot, quaternion)
        world = self.centre + displacement + self.outline @ rot.reshape(3, 3).T
        return (self.signs * (world[:, self.axes] - self.faces)).min(axis=0)


def tub_clearance(
    trajectory: Mapping[str, np.ndarray], params: MachineParams, *, points: int = 24
) -> np.ndarray:
    """Smallest distance from the tub's outline to the cabinet's inner wall faces over time,
    (n,) m (< 0: the tub is beyond a face); see :func:`wall_clearances`."""
    return wall_clearances(trajectory, params, points=points).min(axis=1)


def box_shell_inertia(mass: float, size: tuple[float, float, float]) -> np.ndarray:
    """Principal inertia of a thin-walled box (six faces, uniform area density), kg m^2."""
    a, b, c = size
    faces = (  # (area, offset along its normal axis, normal axis)
        (b * c, a / 2, 0),
        (a * c, b / 2, 1),
        (a * b, c / 2, 2),
    )
    sigma = mass / (2.0 * sum(area for area, _, _ in faces))
    dims = np.array([a, b, c])
    inertia = np.zeros(3)
    for area, offset, normal in faces:
        m_face = 2.0 * sigma * area  # both opposite faces
        for axis in range(3):
            in_plane = [dims[k] for k in range(3) if k != normal and k != axis]
            # plate about its own centre, plus the parallel-axis shift of the offset face
            own = m_face * sum(length**2 for length in in_plane) / 12.0
            shift = m_face * offset**2 if axis != normal else 0.0
            inertia[axis] += own + shift
    return inertia


def parallel_axis(mass: float, offset: np.ndarray) -> np.ndarray:
    """(3, 3) kg m^2: a point mass at ``offset`` (3,) m, about the origin (Steiner)."""
    return mass * (float(offset @ offset) * np.eye(3) - np.outer(offset, offset))
