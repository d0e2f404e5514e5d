"""Controllers on the SDOF twin and the 3D machine (thesis ch. 2.6-2.9, ch. 5)."""

from __future__ import annotations

import numpy as np
import pytest

from washsim3d.control import active
from washsim3d.control import controllers as ctl
from washsim3d.control.design import design_schedule, make_controller
from washsim3d.control.registry import KINDS
from washsim3d.errors import InputError
from washsim3d.machine.dampers import spencer_1997
from washsim3d.machine.model import Constraints
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.machine.params import SdofParams
from washsim3d.quantities import override
from washsim3d.sdof import RPM, amplitude, harmonic_amplitude
from washsim3d.sim.simulation import Simulation
from washsim3d.sim.twin import TwinDamper, simulate_twin, steady_amplitude

P = SdofParams()
W180 = 180 * RPM
VERTICAL = Constraints(cabinet_fixed=True, tub_dofs=("z",))


def _twin(controller, *, dt=2e-4, damper=None, duration=8.0):
    traj = simulate_twin(
        P,
        controller,
        speed_rpm=lambda t: 180.0,
        duration=duration,
        dt=dt,
        damper=damper,
        sample_every=max(1, int(round(1e-3 / dt))),
    )
    return traj, steady_amplitude(traj, W180)


def test_twin_passive_is_eq_2_5():
    # Thesis eq. 2.5 at 180 rpm: 0.0221 m. RK4 at 0.2 ms from rest, 8 s (transient e^-33):
    # within 0.1 %.
    _, x = _twin(ctl.Passive())
    assert x == pytest.approx(float(amplitude(W180, P)), rel=1e-3)
    assert x == pytest.approx(0.0221, abs=5e-5)


def test_acceleration_feedback_adds_mass_eq_5_3():
    # Eq. 5.3: (K + M) x'' + c x' + k x = d; K = 170 gives 0.003724 m at 180 rpm
    # (REFERENCES.md: 0.0037; the thesis text says 0.004). 1 %: the 0.2 ms sensor lag and
    # the 50 us sampled loop.
    _, x = _twin(active.AccelerationFeedback(ctrl_dt=5e-5), dt=5e-5)
    exact = P.unbalance * W180**2 / abs(P.stiffness - (P.mass + 170) * W180**2 + 1j * P.damping * W180)
    assert x == pytest.approx(exact, rel=0.01)
    assert x == pytest.approx(0.0037, abs=5e-5)


def test_repetitive_control_cuts_the_amplitude_50_times():
    # Thesis section 5.2.4: adding repetitive control to the acceleration loop reduces the
    # 180 rpm amplitude about 100 x (0.004 -> 0.00007); the issue asks >= 50 x.
    _, with_af = _twin(active.AccelerationFeedback(ctrl_dt=5e-5), dt=5e-5)
    _, with_rc = _twin(active.Repetitive(ctrl_dt=5e-5), dt=5e-5)
    assert with_af / with_rc >= 50.0


def test_regeneration_spectrum_and_sensitivity():
    # Eq. 5.11 with b = (1 + G_p)/G_p (eq. 5.21): R(w) = 0 < 1 at every frequency, so the
    # repetitive system is stable for any delay (Srinivasan 1991). Fig. 5.13 / eq. 5.18: the
    # multiplying factor M_s = 1 - q e^{-j w T_D}: at the harmonics k/T_D it is |1 - q(jw)|
    # (0.019 at 3 Hz, rising with q's roll-off), half-way between |1 + q| (the error nearly
    # doubles). 1e-9: these are the same closed forms evaluated two ways.
    omega = np.logspace(-1, 4, 2000)
    assert np.all(active.regeneration_spectrum(omega, P) < 1.0)
    period = 1 / 3.0  # 180 rpm
    q = lambda w: 1 / (0.001j * w + 1)  # noqa: E731  eq. 5.20
    harmonics = 2 * np.pi * np.arange(1, 6) / period
    plain, with_rc = active.sensitivity(harmonics, P, period=period)
    np.testing.assert_allclose(with_rc / plain, np.abs(1 - q(harmonics)), rtol=1e-9)
    assert (with_rc / plain)[0] < 0.02
    between = 2 * np.pi * (np.arange(1, 6) + 0.5) / period
    plain, with_rc = active.sensitivity(between, P, period=period)
    np.testing.assert_allclose(with_rc / plain, np.abs(1 + q(between)), rtol=1e-9)


def test_clipped_optimal_desired_force_is_the_lqr_force():
    # Eq. 2.25: f_c = -K z with K = R^-1 B^T X from the Riccati equation; the poles of
    # A - B K are the stable eigenvalues of the Hamiltonian (an independent route).
    c = ctl.ClippedOptimal(sdof=P)
    a, b = ctl.sdof_state_space(P)
    q, r = np.diag([c.q_x, c.q_v]), c.r
    hamiltonian = np.block([[a, -b @ b.T / r], [-q, -a.T]])
    stable = np.sort_complex(np.linalg.eigvals(hamiltonian)[np.linalg.eigvals(hamiltonian).real < 0])
    np.testing.assert_allclose(np.sort_complex(c.closed_loop_poles()), stable, rtol=1e-8)
    m = ctl.Measurements(
        time=0.0,
        drum_speed=W180,
        tub_acceleration=0.0,
        tub_displacement=0.01,
        tub_velocity=-0.2,
        cabinet_velocity=0.0,
        vertical_damper_force=50.0,
    )
    assert c.desired_force(m) == pytest.approx(-(c.gain @ [0.01, -0.2]), rel=1e-12)


def test_lyapunov_matrix_solves_eq_2_18():
    law = ctl.Lyapunov(sdof=P)
    a, _ = ctl.sdof_state_space(P)
    np.testing.assert_allclose(
        a.T @ law.p_matrix + law.p_matrix @ a, -np.diag([P.stiffness, P.mass]), atol=1e-6
    )


# every law that commands the MR damper (mr_scheduled's table is designed: slow)
@pytest.mark.parametrize("name", [k for k, kind in KINDS.items() if kind.needs_mr and k != "mr_scheduled"])
def test_semi_active_laws_stay_in_range_and_only_dissipate(name):
    # Semi-active: the command stays in 0-2.25 V and the dampers never inject energy. The
    # Spencer damper stores energy in its k0 spring and Bouc-Wen element, so F v may dip
    # below zero for an instant (measured: about -1 W against 100-300 W mean) even at a fixed
    # voltage; the work over every revolution is > 0.
    params = override(thesis_2002(), {"suspension.damper_kind": "mr"})
    controller = make_controller(name, params, volts=0.3)
    sim = Simulation(params, constraints=VERTICAL, hold_rpm=180.0, controller=controller, sample_dt=5e-4)
    t = sim.run(2.0)
    assert t["command_volts"].min() >= 0.0 and t["command_volts"].max() <= 2.25
    power = (t["damper_force_n"] * t["damper_velocity_m_s"]).sum(axis=1)
    period = 1 / 3.0
    for k in range(1, 6):
        rev = (t["time"] > 2.0 - k * period) & (t["time"] <= 2.0 - (k - 1) * period)
        assert np.trapezoid(power[rev], t["time"][rev]) > 0.0


def test_sky_ground_hybrid_blends_skyhook_and_groundhook_by_hand():
    # Ahmadian & Pare 2000: F = alpha c_sky |x1'| [x1' v > 0] + (1 - alpha) c_ground |x2'| [-x2' v > 0]
    # (v = x1' - x2', the stroke rate; x1' = v + x2'). alpha = 1 is the continuous skyhook
    # law itself (exact), and a point of each sign case is computed by hand (exact arithmetic
    # up to one rounding: 1e-12 V).
    velocities = [(v, c) for v in (-0.2, -0.05, 0.0, 0.05, 0.2) for c in (-0.1, -0.01, 0.0, 0.01, 0.1)]
    for v, c in velocities:
        sky = ctl.SkyGroundHybrid(alpha=1.0, c_sky=1500.0, c_ground=9e9, newton_per_volt=60.0)
        m = ctl.Measurements(0.0, 0.0, 0.0, 0.0, v, c, 0.0)
        assert sky(m).volts == ctl.skyhook_continuous(v, c, 1500.0, 60.0)
    law = ctl.SkyGroundHybrid(alpha=0.25, c_sky=2000.0, c_ground=4000.0, newton_per_volt=100.0)

    def volts(v: float, c: float) -> float:
        return law(ctl.Measurements(0.0, 0.0, 0.0, 0.0, v, c, 0.0)).volts

    # v = 0.02, x2' = -0.01: x1' = 0.01 (sky on), -x2' v > 0 (ground on):
    # 0.25 * 2000 * 0.01 + 0.75 * 4000 * 0.01
    assert volts(0.02, -0.01) == pytest.approx((5.0 + 30.0) / 100.0, abs=1e-12)
    # v = 0.02, x2' = +0.01: x1' = 0.03 (sky on), ground off: 0.25 * 2000 * 0.03
    assert volts(0.02, 0.01) == pytest.approx(15.0 / 100.0, abs=1e-12)
    # v = 0.005, x2' = -0.01: x1' = -0.005 (sky off), ground on: 0.75 * 4000 * 0.01
    assert volts(0.005, -0.01) == pytest.approx(30.0 / 100.0, abs=1e-12)
    assert volts(1.0, -1.0) == ctl.V_MAX  # clipped to the range
    with pytest.raises(InputError) as err:
        ctl.SkyGroundHybrid(alpha=1.5)
    assert err.value.field == "sky_ground_hybrid.alpha"


def test_active_laws_on_the_3d_machine_match_the_twin():
    # The same controller objects on the 3D machine constrained to one DOF: acceleration
    # feedback within 1 % of eq. 5.3, repetitive control >= 50 x below it.
    params = override(thesis_2002(), {"physics.timestep": 5e-5})
    rows = {}
    for controller in (
        active.AccelerationFeedback(ctrl_dt=5e-5),
        active.Repetitive(sdof=params.to_sdof(), ctrl_dt=5e-5),
    ):
        t = Simulation(
            params, constraints=VERTICAL, hold_rpm=180.0, controller=controller, sample_dt=5e-4
        ).run(6.0)
        last = t["time"] > 6.0 - 5 / 3.0
        rows[controller.name] = harmonic_amplitude(t["time"][last], t["tub_displacement_m"][last, 2], W180)[0]
    exact = P.unbalance * W180**2 / abs(P.stiffness - (P.mass + 170) * W180**2 + 1j * P.damping * W180)
    assert rows["acceleration_feedback"] == pytest.approx(exact, rel=0.01)
    assert rows["acceleration_feedback"] / rows["repetitive"] >= 50.0


def test_mr_damper_suppression_of_section_5_1():
    # Thesis section 5.1: the (structural, 3000 N) Spencer damper at 0.3 V cuts the 180 rpm
    # amplitude from 0.023 to about 0.0004 m ("58 x"). On the twin it cuts 0.0221 m to
    # 0.00063 m (35 x); the washer-sized damper (x 0.15) only to 0.0163 m (1.4 x): the
    # thesis's factor belongs to a damper 10x too strong for a washer.
    _, spencer = _twin(ctl.ConstantVoltage(0.3), damper=TwinDamper(kind="mr", mr=spencer_1997(), count=1))
    assert 0.0221 / spencer > 20.0
    _, washer = _twin(
        ctl.ConstantVoltage(0.3), damper=TwinDamper.of_machine(thesis_2002(), spencer_1997().scaled(0.15))
    )
    assert 0.0221 / washer < 2.0


def test_schedule_is_high_through_resonance_and_low_at_spin():
    # Thesis section 2.5 / ch. 6: maximum damping through resonance (Fig. 2.14: up to
    # 250 rpm), low at spin speed.
    speeds, volts = design_schedule(thesis_2002(), speeds_rpm=np.array([100.0, 155.0, 220.0, 600.0, 1000.0]))
    assert np.all(volts[:3] == 2.25)
    assert np.all(volts[3:] == 0.0)


def test_bad_controller_input():
    with pytest.raises(InputError, match="one of"):
        make_controller("fuzzy", thesis_2002())
    with pytest.raises(InputError, match="volts"):
        ctl.ConstantVoltage(volts=5.0)


def test_gains_and_control_period_are_checked():
    with pytest.raises(InputError, match="acceleration_feedback.gain"):
        active.AccelerationFeedback(gain=-1.0)
    with pytest.raises(InputError, match="clipped_optimal.r"):
        ctl.ClippedOptimal(r=0.0)
    with pytest.raises(InputError, match="ctrl_dt"):
        Simulation(
            thesis_2002(),
            constraints=VERTICAL,
            hold_rpm=180.0,
            controller=active.AccelerationFeedback(ctrl_dt=7e-4),
        )


def test_command_is_held_between_control_steps():
    # DESIGN.md: a controller runs every ctrl_dt (a multiple of the physics step) and its
    # command is held in between, as on a sampled controller.
    class Counting(ctl.SkyhookOnOff):
        ctrl_dt = 5e-3
        calls = 0

        def __call__(self, m):
            Counting.calls += 1
            return super().__call__(m)

    params = override(thesis_2002(), {"suspension.damper_kind": "mr"})
    Simulation(params, constraints=VERTICAL, hold_rpm=180.0, controller=Counting(), sample_dt=5e-4).run(0.5)
    assert Counting.calls == 100  # 0.5 s / 5 ms


def test_active_force_on_the_free_machine_is_reported_with_its_strikes(tmp_path, monkeypatch):
    # Found while comparing controllers: at 800 rpm, acceleration feedback (K = 170) needs
    # about 4 kN between tub and cabinet, five times the machine's weight; the free
    # cabinet is thrown off its feet. (The law as it was: on at every speed above 101 rpm,
    # limited only at 10 kN per actuator; by default it is off above 250 rpm.) With sprung
    # pads the tub went through the cabinet wall and the run stopped as diverged; since
    # issue 23 the bumpers are contact laws whose solid stops hold it (its outline stays
    # within the watchdog's 2 mm of the walls), so the run ends and its result shows what
    # the law does: strikes of hundreds of kN (measured 1.1 MN; a hard 0.5 m/s strike on the
    # bumper rig is 4.3 kN) and the cabinet thrown well off the floor (measured 0.15 m).
    params = override(thesis_2002(), {"physics.timestep": 5e-5})
    unlimited = active.AccelerationFeedback(speed_off_rpm=1600.0, fade_rpm=1.0, force_limit_n=1e4)
    trajectory = Simulation(params, hold_rpm=800.0, controller=unlimited, sample_dt=1e-3).run(2.0)
    assert trajectory["bumper_force_n"].max() > 1e5
    rise = trajectory["cabinet_position_m"][:, 2] - trajectory["cabinet_position_m"][0, 2]
    assert rise.max() > 0.05
    # and in a run directory it is written down as diverged, without metrics
    import json

    from washsim3d.errors import SimulationDiverged
    from washsim3d.inputs.scenario import scenario_from_dict
    from washsim3d.studies import experiment

    def explode(self, duration_s=None, *, progress=None):
        raise SimulationDiverged(12.5, "MuJoCo warning mjWARN_BADQACC after this time")

    monkeypatch.setattr(experiment.Simulation, "run", explode)
    scenario = scenario_from_dict(
        {"name": "boom", "program": {"segment": [{"kind": "hold", "speed_rpm": 100.0, "duration_s": 1.0}]}},
        where="test",
        base_dir=None,
    )
    with pytest.raises(SimulationDiverged):
        experiment.run_scenario(scenario, tmp_path / "boom")
    summary = json.loads((tmp_path / "boom" / "summary.json").read_text())
    assert summary["status"] == "diverged" and summary["time_s"] == 12.5 and "walk_m" not in summary
