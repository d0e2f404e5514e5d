"""Divergence and physics faults: a run that leaves the meaningful range stops, and says
when and why (:class:`~washsim3d.errors.SimulationDiverged`), never passing as a result.

Faults detected:
- non-finite state (qpos, qvel) and every MuJoCo warning (bad qacc, contact or
  constraint buffer overflow, ...): :func:`check_health`;
- energy created without input: the machine's mechanical energy E = kinetic + potential
  may only grow by the work W the actuators (motor, servo, damper callbacks, active
  force) put in, since everything else (dampers, friction, contacts) dissipates. A
  numerical instability creates energy long before it produces NaN;
- the tub passing through the cabinet: its outline more than ``PASS_THROUGH_M`` beyond a
  wall's inner face, checked at every sample (:meth:`Watchdog.on_sample`). The bumpers
  stop the tub 5 mm short of the walls, their solid stops at the faces; an outline 2 mm
  beyond a face means the tub struck faster than both can stop (the message gives the
  wall, the strike speed and the damper actuators' force: the physical cause).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from washsim3d.errors import SimulationDiverged
from washsim3d.machine import names
from washsim3d.machine.geometry import WallClearances
from washsim3d.machine.params import MachineParams
from washsim3d.machine.physics import Washer

ENERGY_SLACK_J = 50.0
ENERGY_SLACK_OF_WORK = 0.05
"""E - E0 - W may exceed 0 by 50 J + 5 % of the actuators' gross work: the work is
integrated from 100 Hz samples (trapezoid; a 16.7 Hz spin ripple gives a few % error)
and E leaves out contact-penetration and polynomial-bellows energy (< 1 J). A blow-up
grows exponentially and crosses any such margin within a few steps of starting."""
PASS_THROUGH_M = 0.002
"""m: the tub's outline 2 mm beyond a wall's inner face has gone through the bumpers."""


def check_health(model: mujoco.MjModel, data: mujoco.MjData, *, last_good: float | None = None) -> None:
    """Stop a run whose state is not finite or that MuJoCo warned about.

    MuJoCo resets the state (and its clock) after a bad acceleration, so the caller passes
    ``last_good``, the time of its last healthy check: the fault lies after it.
    """
    when = last_good if last_good is not None else data.time
    if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
        raise SimulationDiverged(when, "non-finite state (qpos or qvel)")
    counts = data.warning.number  # one array (iterating the warnings' structs took 150 us a check)
    if counts.any():
        index = int(np.flatnonzero(counts)[0])
        raise SimulationDiverged(when, f"MuJoCo warning {mujoco.mjtWarning(index).name} after this time")


class Watchdog:
    """Every fault above, checked as a run goes; keeps the last good state for the report.

    ``walls``: check the tub against the cabinet's walls (off only for studies of the
    suspension alone, whose reduction has no cabinet, such as the SDOF validation).
    """

    def __init__(self, washer: Washer, params: MachineParams, *, walls: bool = True) -> None:
        self.washer, self.params, self.walls = washer, params, walls
        self.model, self.data = washer.model, washer.data
        self.work = 0.0  # J, actuators' net work since start
        self.gross_work = 0.0  # J, the integral of |P|
        self._power = 0.0
        self._time = self.data.time
        self.energy0 = self.energy()
        self._clearances: np.ndarray | None = None  # m, per wall at the last sample
        self._wall_clearances = WallClearances(params)
        self._dampers = [self.model.actuator(a).id for a in names.DAMPER_FORCES]
        self.damper_work = 0.0  # J, the damper actuators' (active or MR force) net work
        self._damper_power = 0.0
        self.last_good = self._state()

    def energy(self) -> float:
        """Kinetic + potential (gravity, springs) energy of the present state, J."""
        m, d = self.model, self.data
        mujoco.mj_energyPos(m, d)
        mujoco.mj_energyVel(m, d)
        return float(d.energy[0] + d.energy[1])

    def on_sample(self) -> None:
        """Integrate the actuators' power from the previous sample to this one, and stop a
        tub that went through a wall (SimulationDiverged, with the last good state)."""
        if self.walls:
            try:  # checked at every sample: the previous one was inside, the fault lies after it
                self._check_tub_inside(since=self._time)
            except SimulationDiverged as err:
                err.last_good_state = self.last_good
                raise
        d = self.data
        power = float(d.actuator_force @ d.actuator_velocity)
        dt = d.time - self._time
        self.work += 0.5 * (power + self._power) * dt
        damper_power = float(d.actuator_force[self._dampers] @ d.actuator_velocity[self._dampers])
        self.damper_work += 0.5 * (damper_power + self._damper_power) * dt
        self._damper_power = damper_power
        self.gross_work += 0.5 * (abs(power) + abs(self._power)) * dt
        self._power, self._time = power, d.time

    def check(self) -> None:
        """Raise SimulationDiverged (at the last good time, with its state) on any fault."""
        last = self.last_good["time_s"]
        try:
            check_health(self.model, self.data, last_good=last)
            excess = self.energy() - self.energy0 - self.work
            if excess > ENERGY_SLACK_J + ENERGY_SLACK_OF_WORK * self.gross_work:
                raise SimulationDiverged(
                    last,
                    f"energy grew by {excess:.0f} J more than the actuators put in "
                    f"({self.work:.0f} J): a numerical instability",
                )
        except SimulationDiverged as err:
            err.last_good_state = self.last_good
            raise
        self.last_good = self._state()

    def _check_tub_inside(self, *, since: float) -> None:
        w = self.washer
        clearances = self._wall_clearances(w.tub_displacement(), w.tub_quaternion())
        previous, self._clearances = self._clearances, clearances
        wall = int(np.argmin(clearances))
        clearance = float(clearances[wall])
        if clearance < -PASS_THROUGH_M:
            # the physical cause: how fast the tub came at that wall since the last sample,
            # and the force the damper actuators (active control, MR) put between tub and cabinet
            dt = self.data.time - since
            speed = (previous[wall] - clearance) / dt if previous is not None and dt > 0 else math.nan
            force = float(np.abs(self.data.actuator_force[self._dampers]).sum())
            raise SimulationDiverged(
                since,
                f"the tub passed through the cabinet: {-clearance * 1e3:.1f} mm beyond the inner face of "
                f"{names.WALLS[wall]} at {self.data.time:.3f} s, struck at {speed:.1f} m/s (the bumpers "
                f"and their solid stops are overrun), with {force / 1e3:.1f} kN from the damper "
                f"actuators (active or MR force) between tub and cabinet, whose net work on the "
                f"suspension so far is {self.damper_work:+.0f} J (> 0: they drive the tub)",
            )

    def _state(self) -> dict[str, Any]:
        d = self.data
        return {"time_s": float(d.time), "qpos": d.qpos.tolist(), "qvel": d.qvel.tolist()}
