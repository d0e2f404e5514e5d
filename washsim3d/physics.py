"""Typed, named access to a washer's MjModel/MjData (as dm_control's ``Physics``).

Metrics and controllers call these accessors and never index raw ``qpos``. Joints that
a :class:`~washsim3d.model.Constraints` removed read as zero.
"""

from __future__ import annotations

import mujoco
import numpy as np

from washsim3d import names


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    return mujoco.mj_name2id(model, kind, name)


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
        self._tendon = {t: model.tendon(t).id for t in (*names.SPRINGS, *names.DAMPERS, *names.BELLOWS)}
        self._element_sites = []  # (tendon id, cabinet site id, tub site id, actuator id or -1)
        for tendon in (*names.SPRINGS, *names.DAMPERS, *names.BELLOWS):
            if tendon in names.SPRINGS:
                cab, tub = names.spring_sites(tendon)
            elif tendon in names.DAMPERS:
                cab, tub = names.damper_sites(tendon)
            else:
                cab, tub = names.bellows_sites(tendon)
            actuator = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{tendon}_force")
            self._element_sites.append(
                (self._tendon[tendon], model.site(cab).id, model.site(tub).id, actuator)
            )
        self.pose_bodies = [model.body(b).id for b in names.POSE_BODIES]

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
    def tub_displacement(self) -> np.ndarray:
        """Tub translation from equilibrium, cabinet frame (x axial, y lateral, z up), m."""
        q = self.data.qpos
        return np.array([q[a] if a >= 0 else 0.0 for a in self._slide_q])

    def tub_velocity(self) -> np.ndarray:
        """Tub translational velocity relative to the cabinet, m/s."""
        v = self.data.qvel
        return np.array([v[a] if a >= 0 else 0.0 for a in self._slide_v])

    def tub_rotation(self) -> np.ndarray:
        """Tub rotation vector relative to the cabinet (roll about x, pitch, yaw), rad."""
        if self._rot_q < 0:
            return np.zeros(3)
        out = np.zeros(3)
        mujoco.mju_quat2Vel(out, self.data.qpos[self._rot_q : self._rot_q + 4], 1.0)
        return out

    # --- drum -------------------------------------------------------------------------
    def drum_angle(self) -> float:
        """Drum angle about the tub axis (encoder), rad."""
        return float(self.data.qpos[self._drum_q]) if self._drum_q >= 0 else 0.0

    def drum_speed(self) -> float:
        """Drum speed relative to the tub, rad/s."""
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
    def cabinet_position(self) -> np.ndarray:
        """Cabinet origin in the world (floor) frame, m."""
        if self._cab_q < 0:
            return np.zeros(3)
        return self.data.qpos[self._cab_q : self._cab_q + 3].copy()

    def cabinet_yaw(self) -> float:
        """Cabinet rotation about the vertical, rad."""
        if self._cab_q < 0:
            return 0.0
        w, x, y, z = self.data.qpos[self._cab_q + 3 : self._cab_q + 7]
        return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))

    def foot_forces(self) -> np.ndarray:
        """Force of the floor on each foot, world frame, shape (4, 3), N (order: names.FEET).

        The contact sensor reports the net force with the normal from the foot to the
        floor; the floor's force on the foot is its negative.
        """
        sd = self.data.sensordata
        return np.array([-sd[s.adr[0] + 1 : s.adr[0] + 4] for s in self._foot_sensors])

    # --- force elements -----------------------------------------------------------------
    def tendon_lengths(self, tendons: tuple[str, ...]) -> np.ndarray:
        return np.array([self.data.ten_length[self._tendon[t]] for t in tendons])

    def damper_strokes(self) -> np.ndarray:
        """Damper lengths, m (order: names.DAMPERS)."""
        return self.tendon_lengths(names.DAMPERS)

    def tendon_forces(self) -> np.ndarray:
        """Scalar force of every suspension tendon (names.SPRINGS, DAMPERS, BELLOWS order), N.

        Positive pushes the ends apart (MuJoCo's sign): spring and bellows polynomial
        stiffness, viscous damping, dry friction (constraint force) and callback actuators.
        """
        m, d = self.model, self.data
        out = np.empty(len(self._element_sites))
        friction = {}
        rows = np.nonzero(d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_FRICTION_TENDON)[0]
        for row in rows:
            friction[int(d.efc_id[row])] = float(d.efc_force[row])
        for i, (t, _, _, actuator) in enumerate(self._element_sites):
            low, high = m.tendon_lengthspring[t]
            length = d.ten_length[t]
            stretch = length - high if length > high else (length - low if length < low else 0.0)
            b, c = m.tendon_stiffnesspoly[t]
            spring = -(m.tendon_stiffness[t] * stretch + b * stretch * abs(stretch) + c * stretch**3)
            v = d.ten_velocity[t]
            db, dc = m.tendon_dampingpoly[t]
            damping = -(m.tendon_damping[t] * v + db * v * abs(v) + dc * v**3)
            out[i] = (
                spring
                + damping
                + friction.get(t, 0.0)
                + (d.actuator_force[actuator] if actuator >= 0 else 0.0)
            )
        return out

    def suspension_force_on_cabinet(self) -> np.ndarray:
        """Total force the springs, dampers and bellows exert on the cabinet, world frame, N.

        A tendon's scalar force f (positive pushes apart) acts on its cabinet anchor as
        -f times the unit vector from that anchor to the tub anchor.
        """
        xpos = self.data.site_xpos
        total = np.zeros(3)
        for force, (_, cab, tub, _) in zip(self.tendon_forces(), self._element_sites, strict=True):
            direction = xpos[tub] - xpos[cab]
            total -= force * direction / np.linalg.norm(direction)
        return total

    def body_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """World positions (4, 3) and quaternions wxyz (4, 4) of cabinet, tub, drum, unbalance."""
        return self.data.xpos[self.pose_bodies].copy(), self.data.xquat[self.pose_bodies].copy()

    def damper_velocities(self) -> np.ndarray:
        """Damper extension rates, m/s."""
        return np.array([self.data.ten_velocity[self._tendon[t]] for t in names.DAMPERS])
