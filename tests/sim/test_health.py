"""Physics faults stop a run with the time, the cause and the last good state
(washsim3d.sim.watchdog; issue 7 part 2). Each fault is provoked on purpose."""

from __future__ import annotations

import dataclasses
import math

import pytest

from washsim3d.control import controllers as ctl
from washsim3d.errors import SimulationDiverged
from washsim3d.machine import names
from washsim3d.machine.model import Constraints
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.sim.simulation import Simulation

VERTICAL = Constraints(cabinet_fixed=True, tub_dofs=("z",))


class ExplicitDamping(ctl.Controller):
    """An active force -c x' applied explicitly through the damper actuators: DESIGN.md's
    warning case. Explicit Euler on M x'' = -c x' is stable only for c dt / M < 2."""

    name = "explicit_damping"
    semi_active = False

    def __init__(self, c: float) -> None:
        self.c = c

    def __call__(self, m: ctl.Measurements) -> ctl.Command:
        return ctl.Command(force=-self.c * m.tub_velocity)


def test_energy_created_by_an_unstable_explicit_force_is_caught_before_nan():
    # c dt / M = 250000 x 0.0005 / 61 = 2.05: each step multiplies the tub's velocity by
    # about -1.05, so its energy grows 1e4-fold within 0.1 s while the actuator's work
    # -c x'^2 is negative: the energy audit must fire at the first check (0.1 s), with
    # the state of the check before.
    sim = Simulation(thesis_2002(), constraints=VERTICAL, hold_rpm=180.0, controller=ExplicitDamping(2.5e5))
    with pytest.raises(SimulationDiverged) as err:
        sim.run(2.0)
    assert "energy grew" in err.value.cause
    assert err.value.time_s < 0.2
    state = err.value.last_good_state
    assert state["time_s"] == err.value.time_s
    assert len(state["qpos"]) == sim.model.nq and all(math.isfinite(q) for q in state["qpos"])


def test_a_stable_explicit_force_is_not_flagged():
    # the same law at c dt / M = 0.4 is stable and dissipative: no false alarm
    sim = Simulation(thesis_2002(), constraints=VERTICAL, hold_rpm=180.0, controller=ExplicitDamping(5e4))
    t = sim.run(1.0)
    assert t["time"][-1] == pytest.approx(1.0)  # ran to the end: no fault raised


class Lift(ctl.Controller):
    """A constant 6 kN pushing the tub up: the springs (16 kN/m) let it rise ~0.37 m."""

    name = "lift"
    semi_active = False

    def __call__(self, m: ctl.Measurements) -> ctl.Command:
        return ctl.Command(force=6000.0)


def test_tub_pushed_through_the_top_panel_is_reported():
    # the actuator's work accounts for the energy, so only the geometry check can see it:
    # the tub's top is ~0.1 m below the top panel, so 0.37 m of rise is far past
    # PASS_THROUGH_M beyond the panel
    # (no contact pairs: with them the four top pads hold the 6 kN, see the next test)
    free = dataclasses.replace(VERTICAL, contacts=False)
    sim = Simulation(thesis_2002(), constraints=free, hold_rpm=0.0, controller=Lift())
    with pytest.raises(SimulationDiverged) as err:
        sim.run(3.0)
    assert "passed through the cabinet" in err.value.cause
    assert err.value.last_good_state is not None


def test_the_top_bumpers_hold_the_tub_under_the_top_panel():
    # The same 6 kN with the bumpers: the four top pads (1 kN each at their 5 mm, then
    # solid) stop the tub; its outline stays within PASS_THROUGH_M of the panel's face.
    from washsim3d.sim.watchdog import PASS_THROUGH_M

    sim = Simulation(thesis_2002(), constraints=VERTICAL, hold_rpm=0.0, controller=Lift())
    trajectory = sim.run(1.0)
    top = trajectory["wall_clearance_m"][:, names.WALLS.index("cabinet_top")]
    assert top.min() > -PASS_THROUGH_M
    # the pads are solid (at their thickness): their springs carry 4 x k t = 4 kN; the
    # rest of the push goes through their solid stops (recorded with them)
    thickness = thesis_2002().bumpers.thickness
    assert trajectory["bumper_deflection_m"][-1].max() > 0.99 * thickness
    assert trajectory["bumper_force_n"][-1].sum() > 4 * thesis_2002().bumpers.stiffness * thickness * 0.99


@pytest.mark.parametrize("warning", ["mjWARN_BADQACC", "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL"])
def test_every_mujoco_warning_stops_the_run_and_names_itself(warning):
    # MuJoCo counts each warning in data.warning; a count above 0 of any kind is a fault,
    # reported at the last good time with the warning's own name
    import mujoco

    from washsim3d.sim.watchdog import check_health

    sim = Simulation(thesis_2002(), constraints=VERTICAL, hold_rpm=180.0)
    m, d = sim.model, sim.washer.data
    check_health(m, d, last_good=0.3)  # no warning: no fault
    d.warning[getattr(mujoco.mjtWarning, warning)].number = 1
    with pytest.raises(SimulationDiverged) as err:
        check_health(m, d, last_good=0.3)
    assert err.value.time_s == 0.3 and warning in err.value.cause
