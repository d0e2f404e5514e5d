"""Rigid-body geometry of the machine: rotations, the feet on the floor, the tub in the cabinet.

Pure numpy on arrays whose leading axes are samples, so the same call serves the live
state (one sample) and a whole recorded trajectory. Quaternions are MuJoCo's (w, x, y, z);
rotation vectors are axis times angle (rad).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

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
    pose; ``offsets`` (feet, 3) m: each point in the cabinet body frame.
    """
    pos = np.asarray(cabinet_pos, dtype=float)
    quat = np.asarray(cabinet_quat, dtype=float)
    return np.stack([pos + quat_rotate(quat, p) for p in np.asarray(offsets, dtype=float)], axis=1)


def tub_clearance(
    trajectory: Mapping[str, np.ndarray], params: MachineParams, *, points: int = 24
) -> np.ndarray:
    """Smallest distance from the tub's rim to the cabinet's inner walls over time, (n,) m (< 0: strike).

    The tub is a cylinder (radius, rear_x..front_x in its frame) moved by the recorded
    ``tub_displacement_m`` (n, 3) and ``tub_rotation_rad`` (n, 3) relative to the cabinet
    (any mapping with those signals: a Trajectory, or one live sample); walls: sides, top
    panel, base, back and front panels of the cabinet box.
    """
    t, c = params.tub, params.cabinet
    angles = np.linspace(0.0, 2 * math.pi, points, endpoint=False)
    rim = np.concatenate(
        [
            np.column_stack([np.full(points, x), t.radius * np.cos(angles), t.radius * np.sin(angles)])
            for x in (t.rear_x, t.front_x)
        ]
    )
    centre = np.array([t.center_x, 0.0, t.center_z]) + trajectory["tub_displacement_m"]
    quat = rotvec_to_quat(trajectory["tub_rotation_rad"])
    hx, hy = c.depth / 2, c.width / 2
    floor_z, top_z = 3.5 * c.foot_radius, c.height - 0.01  # inner faces of base and top panels
    clearance = np.full(len(centre), np.inf)
    for p in rim:
        world = centre + quat_rotate(quat, p)
        gaps = np.stack(
            [
                hy - np.abs(world[:, 1]),
                world[:, 2] - floor_z,
                top_z - world[:, 2],
                world[:, 0] + hx,
                hx - world[:, 0],
            ],
            axis=1,
        )
        clearance = np.minimum(clearance, gaps.min(axis=1))
    return clearance
