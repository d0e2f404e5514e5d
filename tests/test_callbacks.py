"""The compiled control callback against the Python reference (DESIGN.md: fast code is
tested against a plain reference, as MuJoCo's rollout is).

Both callbacks run the same laws (register_jitable functions, interpreted or compiled by
numba) in the same order, so every recorded signal must agree to round-off. Tolerance:
1e-9 of each signal's range. Numba compiles IEEE arithmetic without fast-math, so the
two usually agree bit for bit; the margin only admits a libm difference in exp or pow
(1 ulp), which a second of lightly damped dynamics amplifies by far less than 1e3.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from washsim3d import controllers as ctl
from washsim3d.compare import make_controller
from washsim3d.errors import InputError
from washsim3d.model import Constraints
from washsim3d.params import override, thesis_2002
from washsim3d.programs import Program, Segment
from washsim3d.simulation import Simulation
from washsim3d.trajectory import SIGNAL_UNITS

VERTICAL = Constraints(cabinet_fixed=True, tub_dofs=("z",))
RTOL = 1e-9  # of each signal's range; see the module docstring

SPIN_UP = Program(
    name="spin_up",
    segments=(
        Segment(kind="tumble", duration_s=0.6, speed_rpm=52.0, turn_s=0.2, pause_s=0.05),
        Segment(kind="ramp", duration_s=0.5, to_rpm=300.0),
        Segment(kind="hold", duration_s=0.2, speed_rpm=300.0),
        Segment(kind="coast", duration_s=0.2),
    ),
)


def assert_same_trajectory(make: callable, duration: float | None = None) -> None:
    reference = make(compiled=False)
    fast = make(compiled=True)
    assert fast.compiled and not reference.compiled
    a, b = reference.run(duration), fast.run(duration)
    for name in SIGNAL_UNITS:
        x, y = a[name], b[name]
        assert x.shape == y.shape, name
        scale = max(float(np.nanmax(x) - np.nanmin(x)), 1e-12)
        np.testing.assert_allclose(y, x, rtol=0, atol=RTOL * scale, err_msg=name)  # NaN where NaN
    # and the element states the run leaves behind
    for attr in ("volts", "active_force", "_steps"):
        assert getattr(reference, attr) == pytest.approx(getattr(fast, attr), rel=1e-12, abs=1e-12)


MR = override(thesis_2002(), {"suspension.damper_kind": "mr"})


def test_default_machine_with_mr_dampers_skyhook_and_pi_drive():
    # the bench scenario: two Spencer dampers, a semi-active law, the PI drive on a program
    # that tumbles, ramps, holds and coasts (every branch of the program table and drive)
    assert_same_trajectory(
        lambda compiled: Simulation(
            MR, program=SPIN_UP, controller=ctl.SkyhookOnOff(), sample_dt=0.005, compiled=compiled
        )
    )


@pytest.mark.parametrize(
    "name",
    [
        "passive",
        "mr_constant",
        "mr_scheduled",
        "skyhook_continuous",
        "groundhook",
        "lyapunov",
        "bang_bang",
        "clipped_optimal",
    ],
)
def test_every_compiled_semi_active_law(name):
    # one DOF at 180 rpm (thesis section 5.1): the on/off laws switch many times a second
    schedule = (np.array([0.0, 150.0, 400.0]), np.array([0.3, 1.2, 0.5]))
    controller = make_controller(name, MR, volts=0.3, schedule=schedule)
    controller.ctrl_dt = 1e-3  # every 2 steps: the held command is exercised too
    assert_same_trajectory(
        lambda compiled: Simulation(
            MR, constraints=VERTICAL, hold_rpm=180.0, controller=controller, sample_dt=5e-4, compiled=compiled
        ),
        0.5,
    )


def test_acceleration_feedback_on_viscous_dampers():
    # the active law (its filter state lives in the callback) on the one-DOF machine
    params = override(thesis_2002(), {"physics.timestep": 5e-5})
    assert_same_trajectory(
        lambda compiled: Simulation(
            params,
            constraints=VERTICAL,
            hold_rpm=180.0,
            controller=ctl.AccelerationFeedback(),
            sample_dt=1e-3,
            compiled=compiled,
        ),
        0.2,
    )


def test_bingham_damper_at_constant_voltage():
    # the Bingham callback writes the model's tendon friction and damping as u filters
    params = override(thesis_2002(), {"suspension.damper_kind": "bingham"})
    assert_same_trajectory(
        lambda compiled: Simulation(
            params, constraints=VERTICAL, hold_rpm=180.0, volts=1.5, sample_dt=5e-4, compiled=compiled
        ),
        0.5,
    )


def test_a_law_without_compiled_twin_runs_in_python():
    # repetitive control keeps its delay line in Python; a subclass that changes __call__
    # must not silently run its parent's compiled law
    class Louder(ctl.SkyhookOnOff):
        def __call__(self, m):
            return ctl.Command(volts=2.0)

    assert not Simulation(MR, hold_rpm=180.0, controller=Louder()).compiled
    sdof = MR.to_sdof()
    assert not Simulation(MR, hold_rpm=180.0, controller=ctl.Repetitive(sdof=sdof, ctrl_dt=5e-4)).compiled
    with pytest.raises(InputError, match="compiled"):
        Simulation(MR, hold_rpm=180.0, controller=Louder(), compiled=True)


def test_runs_continue_and_the_callback_is_removed():
    # two half runs equal one whole run (states go back to the Python objects between
    # runs), and no callback is left installed afterwards
    whole = Simulation(MR, program=SPIN_UP, controller=ctl.SkyhookOnOff(), sample_dt=0.005).run(1.0)
    sim = Simulation(MR, program=SPIN_UP, controller=ctl.SkyhookOnOff(), sample_dt=0.005)
    sim.run(0.5)
    second = sim.run(0.5)
    assert mujoco.get_mjcb_control() is None
    z = whole["tub_displacement_m"][-1]
    assert np.abs(second["tub_displacement_m"][-1] - z).max() <= RTOL * np.ptp(whole["tub_displacement_m"])


def test_signals_do_not_depend_on_the_recorder_block(monkeypatch):
    # the recorder turns raw frames into signals block by block (memory); block edges
    # must not show: a 7-sample block gives the very same trajectory as one block
    from washsim3d import simulation

    def run() -> dict:
        sim = Simulation(MR, program=SPIN_UP, controller=ctl.SkyhookOnOff(), sample_dt=0.005)
        return sim.run(1.0).signals

    whole = run()
    monkeypatch.setattr(simulation._Recorder, "BLOCK", 7)
    blocks = run()
    for name in SIGNAL_UNITS:
        np.testing.assert_array_equal(blocks[name], whole[name], err_msg=name)
