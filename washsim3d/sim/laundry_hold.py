"""Holding the laundry to the drum in the spin (issue 24 item 3): the cost kept in bounds.

At a spin the lumps lie still on the wall, pressed by many g, and their contacts are most of
a step's cost (40 contacts, 130 constraint rows for twelve lumps at 600 rpm). A lump that has
stayed put on the drum (its place in the drum's frame within :data:`STILL_M` of where it came
to rest) for ``load.lump_hold_after_s`` while the Froude number at its radius is at least
``load.lump_hold_froude`` is held: its weld to the drum (laundry.apply_laundry, built off) is
switched on at its present pose, and its contacts with the drum are switched off (contype
laundry.HELD_BIT: it still meets the free lumps). It is let go, welds off and contacts back,
when the drum slows below its sticking speed (Fr < 1 at its radius). Called by the run loop
after each sample block, as the supervisors are (washsim3d.sim.supervisor): one Python call
per sample, never one per physics step.

docs/topics/laundry.md gives the held and free runs side by side (tub motion, walk, cost).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from washsim3d.machine import names
from washsim3d.machine.geometry import quat_rotate
from washsim3d.machine.laundry import HELD_BIT, LUMP_BIT, lump_bodies
from washsim3d.machine.params import MachineParams

STILL_M = 0.003
"""A lump stays put while its place in the drum's frame keeps within this of where it was when
it came to rest, m (3 mm: its contacts give by a millimetre or two as the tub shakes; a lump
sliding on the wall or rolling over a lifter moves tenths of metres a second)."""


class LaundryHold:
    """Holds and lets go the lumps of one run's model (rewrites its weld and contact fields)."""

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, params: MachineParams, *, sample_dt: float
    ):
        self.model, self.data, self.dt = model, data, sample_dt
        self.froude = params.load.lump_hold_froude
        self.after = params.load.lump_hold_after_s
        self.gravity = params.physics.gravity
        self.lumps = np.array(lump_bodies(model), dtype=int)
        n = len(self.lumps)
        self.geoms = np.array([model.geom(names.lump_geom(i)).id for i in range(n)], dtype=int)
        self.welds = np.array([model.equality(names.lump_hold(i)).id for i in range(n)], dtype=int)
        self.drum = model.body(names.DRUM).id
        self.drum_v = model.jnt_dofadr[model.joint(names.DRUM_SPIN).id]
        self.held = np.zeros(n, dtype=bool)
        self.still_s = np.zeros(n)  # how long each lump has stayed put at >= the hold's Froude number
        self.rest: np.ndarray | None = None  # where each came to rest, drum frame
        self.holds = self.releases = 0
        self.first_hold_s: float | None = None

    def _local(self) -> np.ndarray:
        """Each lump's centre in the drum's frame now, (n, 3) m."""
        d = self.data
        conj = d.xquat[self.drum] * np.array([1.0, -1.0, -1.0, -1.0])
        return quat_rotate(conj[None], d.xpos[self.lumps] - d.xpos[self.drum])

    def on_sample(self) -> None:
        """Look at every lump: hold those that stayed put long enough, let go those below Fr 1."""
        if not len(self.lumps):
            return
        local = self._local()
        omega = float(self.data.qvel[self.drum_v])
        froude = omega * omega * np.hypot(local[:, 1], local[:, 2]) / self.gravity
        if self.rest is None:
            self.rest = local.copy()
        put = (np.linalg.norm(local - self.rest, axis=1) < STILL_M) & (froude >= self.froude) & ~self.held
        self.still_s = np.where(put, self.still_s + self.dt, 0.0)
        self.rest[~put] = local[~put]  # a lump that moved comes to rest anew where it is
        for i in np.flatnonzero(self.held & (froude < 1.0)):
            self._release(int(i))
        if self.froude > 0:
            for i in np.flatnonzero(~self.held & (self.still_s >= self.after - 1e-9)):
                self._hold(int(i))

    def _hold(self, i: int) -> None:
        """Weld lump i to the drum where it lies (the drum's pose in the lump's frame)."""
        m, d = self.model, self.data
        lump, e = self.lumps[i], self.welds[i]
        conj = d.xquat[lump] * np.array([1.0, -1.0, -1.0, -1.0])
        m.eq_data[e, 0:3] = 0.0  # the anchor at the lump's centre
        m.eq_data[e, 3:6] = quat_rotate(conj, d.xpos[self.drum] - d.xpos[lump])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, conj, d.xquat[self.drum])
        m.eq_data[e, 6:10] = quat
        m.eq_data[e, 10] = 1.0  # torquescale
        d.eq_active[e] = 1
        m.geom_contype[self.geoms[i]] = HELD_BIT
        m.geom_conaffinity[self.geoms[i]] = 0
        self.held[i] = True
        self.still_s[i] = 0.0
        self.holds += 1
        if self.first_hold_s is None:
            self.first_hold_s = float(d.time)

    def _release(self, i: int) -> None:
        self.data.eq_active[self.welds[i]] = 0
        self.model.geom_contype[self.geoms[i]] = LUMP_BIT
        self.model.geom_conaffinity[self.geoms[i]] = LUMP_BIT | HELD_BIT
        self.held[i] = False
        self.releases += 1

    def summary(self) -> dict[str, Any]:
        """What the hold did, for summary.json."""
        return {
            "hold_froude": self.froude,
            "hold_after_s": self.after,
            "holds": self.holds,
            "releases": self.releases,
            "first_hold_s": self.first_hold_s,
            "held_at_end": int(self.held.sum()),
        }
