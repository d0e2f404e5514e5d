"""Typed, named access to a washer's MjModel/MjData (as dm_control's ``Physics``).

Metrics and controllers call these accessors and never index raw ``qpos``. Joints that
a :class:`~washsim3d.machine.model.Constraints` removed read as zero.

The accessors read the live MjData, or, given recorded :class:`Frames` arrays (first
axis: samples), the same quantity for every sample at once: a simulation copies a few
raw MjData arrays per sample (cheap) and derives the named signals after the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from washsim3d.machine import geometry, names
from washsim3d.machine.laundry import lump_bodies, unbalance_of_points


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    return mujoco.mj_name2id(model, kind, name)


_FRICTION_TENDON = int(mujoco.mjtConstraint.mjCNSTR_FRICTION_TENDON)
"""As an int: numpy compares an array with MuJoCo's enum element by element (50 us a sample)."""
RAW_FIELDS = ("qpos", "qvel", "sensordata", "ten_length", "ten_velocity", "actuator_force", "site_xpos")
"""MjData arrays a :class:`Frames` records as they are."""


@dataclass
class Frames:
    """Raw MjData arrays at ``n`` samples (first axis), plus what MjData does not hold
    directly: the dry-friction force of each tendon and the tendon damping in effect
    (callbacks may change it, the Bingham damper does)."""

    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    sensordata: np.ndarray
    ten_length: np.ndarray
    ten_velocity: np.ndarray
    actuator_force: np.ndarray
    site_xpos: np.ndarray
    xpos: np.ndarray  # (n, pose bodies, 3)
    xquat: np.ndarray  # (n, pose bodies, 4)
    laundry_xpos: np.ndarray  # (n, k, 3): the masses the unbalance is measured from (Washer.unbalance)
    tendon_friction: np.ndarray
    tendon_damping: np.ndarray

    def trimmed(self, n: int) -> Frames:
        return Frames(**{k: v[:n] for k, v in vars(self).items()})


class Washer:
    """A compiled washer model with its data, and named accessors (SI units)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        self.model = model
        self.data = data if data is not None else mujoco.MjData(model)
        joint = mujoco.mjtObj.mjOBJ_JOINT
        self._slide_q = [self._qadr(j) for j in names.TUB_SLIDES]
        self._slide_v = [self._vadr(j) for j in names.TUB_SLIDES]
        self._rot_q = self._qadr(names.TUB_ROT)
        self._rot_v = self._vadr(names.TUB_ROT)
        self._cab_q = self._qadr(names.CABINET_FREE)
        self._cab_v = self._vadr(names.CABINET_FREE)
        self._drum_q = self._qadr(names.DRUM_SPIN)
        self._drum_v = self._vadr(names.DRUM_SPIN)
        self.has_free_cabinet = _id(model, joint, names.CABINET_FREE) >= 0
        self.tub_body = model.body(names.TUB).id
        self.cabinet_body = model.body(names.CABINET).id
        self.servo = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names.DRUM_SERVO)
        self.motor = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names.DRUM_MOTOR)
        self._foot_sensors = [model.sensor(s) for s in names.FOOT_FORCES]
        # the optional elements (side damper, strut mounts) where the parameters built them
        optional = [t for t in names.OPTIONAL_ELEMENTS if _id(model, mujoco.mjtObj.mjOBJ_TENDON, t) >= 0]
        self.elements = (*names.SPRINGS, *names.DAMPERS, *names.BELLOWS, *optional)
        self._tendon = {t: model.tendon(t).id for t in self.elements}
        self._element_sites = []  # (tendon id, cabinet site id, tub site id, actuator id or -1)
        for tendon in self.elements:
            cab, tub = names.element_sites(tendon)
            actuator = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{tendon}_force")
            self._element_sites.append(
                (self._tendon[tendon], model.site(cab).id, model.site(tub).id, actuator)
            )
        self.pose_bodies = [model.body(b).id for b in names.POSE_BODIES]
        # what the unbalance is measured from: the laundry's lumps, else the point mass
        self.lumps = lump_bodies(model)
        self._unbalance_bodies = self.lumps or [model.body(names.UNBALANCE).id]
        self._unbalance_masses = model.body_mass[self._unbalance_bodies].copy()
        # each foot sphere: its pad body's place on the cabinet (plus the geom's offset on it)
        # and, along the cabinet's z, its slide (the rubber's compression; -1: joint removed)
        self._foot_offsets = np.array(
            [
                model.body_pos[model.geom_bodyid[model.geom(f).id]] + model.geom_pos[model.geom(f).id]
                for f in names.FEET
            ]
        )
        self._foot_q = [self._qadr(names.foot_joint(f)) for f in names.FEET]

    def _qadr(self, joint: str) -> int:
        j = _id(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        return -1 if j < 0 else int(self.model.jnt_qposadr[j])

    def _vadr(self, joint: str) -> int:
        j = _id(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        return -1 if j < 0 else int(self.model.jnt_dofadr[j])

    def reset_home(self) -> None:
        """Static equilibrium (the ``home`` keyframe)."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, 0)
        mujoco.mj_forward(self.model, self.data)

    # --- tub, relative to the cabinet -------------------------------------------------
    def tub_displacement(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """Tub translation from equilibrium, cabinet frame (x axial, y lateral, z up), m."""
        return _pick(self.data.qpos if qpos is None else qpos, self._slide_q)

    def tub_velocity(self, qvel: np.ndarray | None = None) -> np.ndarray:
        """Tub translational velocity relative to the cabinet, m/s."""
        return _pick(self.data.qvel if qvel is None else qvel, self._slide_v)

    def tub_rotation(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """Tub rotation vector relative to the cabinet (roll about x, pitch, yaw), rad."""
        q = self.data.qpos if qpos is None else qpos
        out = np.zeros((*q.shape[:-1], 3))
        if self._rot_q < 0:
            return out
        quats = q[..., self._rot_q : self._rot_q + 4]
        for index in np.ndindex(q.shape[:-1]):
            mujoco.mju_quat2Vel(out[index], quats[index], 1.0)
        return out

    def tub_quaternion(self) -> np.ndarray:
        """The tub's orientation relative to the cabinet now, a unit quaternion (w first)."""
        if self._rot_q < 0:
            return np.array([1.0, 0.0, 0.0, 0.0])
        return self.data.qpos[self._rot_q : self._rot_q + 4]

    # --- drum -------------------------------------------------------------------------
    def drum_angle(self, qpos: np.ndarray | None = None) -> float | np.ndarray:
        """Drum angle about the tub axis (encoder), rad."""
        if qpos is not None:
            return _pick(qpos, [self._drum_q])[..., 0]
        return float(self.data.qpos[self._drum_q]) if self._drum_q >= 0 else 0.0

    def drum_speed(self, qvel: np.ndarray | None = None) -> float | np.ndarray:
        """Drum speed relative to the tub, rad/s."""
        if qvel is not None:
            return _pick(qvel, [self._drum_v])[..., 0]
        return float(self.data.qvel[self._drum_v]) if self._drum_v >= 0 else 0.0

    def hold_drum_speed(self, speed: float) -> None:
        """Command the speed servo (rad/s)."""
        self.data.ctrl[self.servo] = speed

    def set_drum_speed(self, speed: float) -> None:
        """Set the drum's present speed (rad/s), e.g. to start a run already at speed."""
        if self._drum_v >= 0:
            self.data.qvel[self._drum_v] = speed

    def cabinet_vertical_velocity(self) -> float:
        """Vertical velocity of the cabinet on the floor, m/s (0 when it is fixed)."""
        return float(self.data.qvel[self._cab_v + 2]) if self._cab_v >= 0 else 0.0

    # --- cabinet on the floor -----------------------------------------------------------
    def cabinet_position(self, qpos: np.ndarray | None = None) -> np.ndarray:
        """Cabinet origin in the world (floor) frame, m."""
        q = self.data.qpos if qpos is None else qpos
        if self._cab_q < 0:
            return np.zeros((*q.shape[:-1], 3))
        return q[..., self._cab_q : self._cab_q + 3].copy()

    def cabinet_yaw(self, qpos: np.ndarray | None = None) -> float | np.ndarray:
        """Cabinet rotation about the vertical, rad."""
        q = self.data.qpos if qpos is None else qpos
        if self._cab_q < 0:
            return 0.0 if qpos is None else np.zeros(q.shape[:-1])
        w, x, y, z = np.moveaxis(q[..., self._cab_q + 3 : self._cab_q + 7], -1, 0)
        yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return float(yaw) if qpos is None else yaw

    def foot_forces(self, sensordata: np.ndarray | None = None) -> np.ndarray:
        """Force of the floor on each foot, world frame, shape (..., 4, 3), N (order: names.FEET).

        The contact sensor reports the net force with the normal from the foot to the
        floor; the floor's force on the foot is its negative.
        """
        sd = self.data.sensordata if sensordata is None else sensordata
        return np.stack([-sd[..., s.adr[0] + 1 : s.adr[0] + 4] for s in self._foot_sensors], axis=-2)

    # --- force elements -----------------------------------------------------------------
    def tendon_lengths(self, tendons: tuple[str, ...], ten_length: np.ndarray | None = None) -> np.ndarray:
        length = self.data.ten_length if ten_length is None else ten_length
        return length[..., [self._tendon[t] for t in tendons]]

    def damper_strokes(self, ten_length: np.ndarray | None = None) -> np.ndarray:
        """Damper lengths, m (order: names.DAMPERS)."""
        return self.tendon_lengths(names.DAMPERS, ten_length)

    # --- recorded frames -----------------------------------------------------------------
    def new_frames(self, n: int) -> Frames:
        """Empty frames for ``n`` samples."""
        d, nt = self.data, self.model.ntendon
        raw = {k: np.empty((n, *getattr(d, k).shape)) for k in RAW_FIELDS}
        poses = len(self.pose_bodies)
        return Frames(
            time=np.empty(n),
            **raw,
            xpos=np.empty((n, poses, 3)),
            xquat=np.empty((n, poses, 4)),
            laundry_xpos=np.empty((n, len(self._unbalance_bodies), 3)),
            tendon_friction=np.zeros((n, nt)),
            tendon_damping=np.empty((n, nt)),
        )

    def capture(self, frames: Frames, k: int) -> None:
        """Copy the live data into sample ``k`` of ``frames``."""
        m, d = self.model, self.data
        frames.time[k] = d.time
        frames.qpos[k] = d.qpos
        frames.qvel[k] = d.qvel
        frames.sensordata[k] = d.sensordata
        frames.ten_length[k] = d.ten_length
        frames.ten_velocity[k] = d.ten_velocity
        frames.actuator_force[k] = d.actuator_force
        frames.site_xpos[k] = d.site_xpos
        frames.xpos[k] = d.xpos[self.pose_bodies]
        frames.xquat[k] = d.xquat[self.pose_bodies]
        frames.laundry_xpos[k] = d.xpos[self._unbalance_bodies]
        frames.tendon_damping[k] = m.tendon_damping
        if m.tendon_frictionloss.any():  # (a Bingham damper sets it as it goes)
            friction = frames.tendon_friction[k]
            friction[:] = 0.0
            rows = np.nonzero(d.efc_type[: d.nefc] == _FRICTION_TENDON)[0]
            friction[d.efc_id[rows]] = d.efc_force[rows]

    def frame(self) -> Frames:
        """The live data as one frame."""
        frames = self.new_frames(1)
        self.capture(frames, 0)
        return frames

    # --- force elements (from frames) ------------------------------------------------------
    def tendon_forces(self, frames: Frames | None = None) -> np.ndarray:
        """Scalar force of every suspension tendon (``self.elements``: names.SPRINGS, DAMPERS,
        BELLOWS, then the optional elements built), N;
        shape (samples, tendons) for frames, (tendons,) for the live data.

        Positive pushes the ends apart (MuJoCo's sign): spring and bellows polynomial
        stiffness, viscous damping, dry friction (constraint force) and callback actuators.
        """
        f = self.frame() if frames is None else frames
        m = self.model
        t = np.array([e[0] for e in self._element_sites])
        actuators = np.array([e[3] for e in self._element_sites])
        low, high = m.tendon_lengthspring[t, 0], m.tendon_lengthspring[t, 1]
        length = f.ten_length[:, t]
        stretch = np.where(length > high, length - high, np.where(length < low, length - low, 0.0))
        b, c = m.tendon_stiffnesspoly[t, 0], m.tendon_stiffnesspoly[t, 1]
        spring = -(m.tendon_stiffness[t] * stretch + b * stretch * np.abs(stretch) + c * stretch**3)
        v = f.ten_velocity[:, t]
        db, dc = m.tendon_dampingpoly[t, 0], m.tendon_dampingpoly[t, 1]
        damping = -(f.tendon_damping[:, t] * v + db * v * np.abs(v) + dc * v**3)
        actuated = np.where(actuators >= 0, f.actuator_force[:, np.maximum(actuators, 0)], 0.0)
        out = spring + damping + f.tendon_friction[:, t] + actuated
        return out if frames is not None else out[0]

    def suspension_force_on_cabinet(self, frames: Frames | None = None) -> np.ndarray:
        """Total force the springs, dampers and bellows exert on the cabinet, world frame, N.

        A tendon's scalar force f (positive pushes apart) acts on its cabinet anchor as
        -f times the unit vector from that anchor to the tub anchor.
        """
        f = self.frame() if frames is None else frames
        cab = [e[1] for e in self._element_sites]
        tub = [e[2] for e in self._element_sites]
        direction = f.site_xpos[:, tub] - f.site_xpos[:, cab]
        unit = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
        total = -(self.tendon_forces(f)[..., None] * unit).sum(axis=1)
        return total if frames is not None else total[0]

    def foot_offsets(self) -> np.ndarray:
        """Where each foot meets the cabinet, cabinet frame, (4, 3) m: a rubber foot's pad
        body (its sphere's centre, spring unloaded), a contact foot's sphere centre."""
        return self._foot_offsets.copy()

    def foot_positions(self, frames: Frames | None = None) -> np.ndarray:
        """World position of each foot sphere's centre (order: names.FEET), m; shape
        (samples, 4, 3) for frames, (4, 3) for the live data. Each foot rides on its pad's
        vertical slide in the cabinet: the cabinet's recorded pose and the slides' qpos
        carry them."""
        f = self.frame() if frames is None else frames
        pos, quat = self.body_poses(f)
        cabinet = names.POSE_BODIES.index(names.CABINET)
        offsets = np.broadcast_to(self._foot_offsets, (len(f.qpos), *self._foot_offsets.shape)).copy()
        offsets[..., 2] += _pick(f.qpos, self._foot_q)
        out = geometry.foot_positions(pos[:, cabinet], quat[:, cabinet], offsets)
        return out if frames is not None else out[0]

    def body_poses(self, frames: Frames | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World positions (..., 4, 3) and quaternions wxyz (..., 4, 4) of cabinet, tub, drum, unbalance."""
        if frames is not None:
            return frames.xpos, frames.xquat
        return self.data.xpos[self.pose_bodies].copy(), self.data.xquat[self.pose_bodies].copy()

    def unbalance(self, frames: Frames | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The unbalance about the drum axis, measured from the masses the drum carries:
        (m_u (samples,) kg m, its axial position (samples,) m, drum frame, towards the door).

        The one place a run's unbalance comes from (its signals ``unbalance_kg_m`` and
        ``unbalance_axial_m``): a laundry load's lumps as they lie (laundry.unbalance_of_points),
        a point load's mass (the same sum over one point: m r and its x, constant)."""
        f = self.frame() if frames is None else frames
        drum = names.POSE_BODIES.index(names.DRUM)
        return unbalance_of_points(self._unbalance_masses, f.laundry_xpos, f.xpos[:, drum], f.xquat[:, drum])

    def tub_slide_addresses(self) -> list[int]:
        """qpos addresses of the tub's x, y, z slides (-1 where the model lacks one)."""
        return list(self._slide_q)

    def vertical_addresses(self) -> dict[str, int]:
        """Where the control step reads the vertical coordinates and the drum (-1: the model
        lacks the joint): qpos of the tub's z slide, qvel of it, of the cabinet's z and of
        the drum, and the motor actuator."""
        return {
            "slide_zq": self._slide_q[2],
            "slide_zv": self._slide_v[2],
            "cabinet_vz": self._cab_v + 2 if self._cab_v >= 0 else -1,
            "drum_v": self._drum_v,
            "motor": self.motor,
        }


def _pick(values: np.ndarray, addresses: list[int]) -> np.ndarray:
    """values[..., a] for each address, 0 where the address is -1 (a removed joint)."""
    out = np.zeros((*values.shape[:-1], len(addresses)))
    for i, a in enumerate(addresses):
        if a >= 0:
            out[..., i] = values[..., a]
    return out
