"""The speed ripple at the 100 rpm plateau (thesis ch. 3) and the spin supervisor (issue 16)."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from washsim3d.analysis import sections
from washsim3d.control.supervision import DISTRIBUTION_RPM, SpinSupervisor
from washsim3d.errors import InputError
from washsim3d.inputs.programs import Program, Segment
from washsim3d.inputs.scenario import scenario_from_dict
from washsim3d.machine.drive import MotorParams
from washsim3d.machine.parameter_sets import thesis_2002_friction
from washsim3d.quantities import override
from washsim3d.sim.simulation import Simulation
from washsim3d.sim.supervisor import ATTEMPT_ROWS, SpinSupervision, program_table, used_rows
from washsim3d.studies import ripple

NOMINAL = override(thesis_2002_friction(), {"floor.friction": 0.3, "physics.timestep": 0.00025})
"""walk_nominal's machine and floor (experiments/walk_nominal.toml)."""


def test_linear_drive_ripple_matches_the_drum_only_machine():
    # Reference: the linearised drive of thesis eqs. 3.14-3.23 and 3.30 (washsim3d.studies.ripple):
    # std = |H(j w0)| m g r / sqrt(2) for the 1-DOF drum under PI control at 100 rpm, 800 g
    # at 198 mm (section 3.3.2). Tolerance 2 %: the run is the nonlinear drum (the torque is
    # m g r cos(theta) with theta modulated by the ripple itself, 3 % of w0) read by the
    # supervisor's 5 s window 3 s after the plateau starts (the loop's slowest pole, -4.2 1/s,
    # leaves < 1e-5 of the start transient); measured 0.7 %.
    case = ripple.thesis_case(NOMINAL)
    torque = ripple.THESIS_800G_KG * 9.81 * ripple.THESIS_RADIUS_M
    linear = ripple.Drive.of(case).ripple_std_rpm(torque)
    simulated = ripple.measured_ripple(case, constraints=ripple.DRUM_ONLY, settle_s=3.0, measure_s=5.0)
    assert simulated == pytest.approx(linear, rel=0.02)


def test_no_stable_pi_gains_reach_the_thesis_measured_ripple_with_this_motor():
    # Reference: the linearised drive (thesis eqs. 3.14-3.23, 3.30). With L = 0 the
    # back-EMF's damping bounds the ripple for any gains: Re Z >= B + K_T K_m / R (exact
    # algebra, checked on a grid to round-off). With the machine's L = 50 mH no stable
    # gains on a grid of K_p 0-20 V s/rad, K_I 0-600 V/rad reach the thesis's 10.37 rpm at
    # 800 g (section 3.2): the largest (K_p = 0, K_I near J w0^2 R / K_T = 85 V/rad, a loop
    # resonant at the rotation frequency) is 8.2 rpm; nor does the undriven drum.
    case = ripple.thesis_case(NOMINAL)
    torque = ripple.THESIS_800G_KG * 9.81 * ripple.THESIS_RADIUS_M
    kp, ki = np.linspace(0.0, 20.0, 41), np.linspace(0.0, 600.0, 121)
    no_l = ripple.Drive.of(case, MotorParams(inductance=1e-12))
    m = no_l.motor
    damping = no_l.bearing + m.torque_constant * m.back_emf / m.resistance
    bound = torque / damping / math.sqrt(2.0) / ripple.RPM
    assert no_l.largest_over_gains(torque, kp=kp, ki=ki)[0] <= bound * (1 + 1e-9)
    drive = ripple.Drive.of(case)
    largest, best_kp, best_ki = drive.largest_over_gains(torque, kp=kp, ki=ki)
    assert largest < ripple.THESIS_800G_STD_RPM and best_kp == 0.0 and 80.0 <= best_ki <= 90.0
    assert drive.open_loop_rpm(torque) < ripple.THESIS_800G_STD_RPM  # the drum's inertia alone


@pytest.mark.parametrize("unbalance_kg_m", [0.25, 0.55])
def test_the_estimator_reads_the_unbalance_within_its_stated_error(unbalance_kg_m):
    # The calibration (washsim3d.control.supervision, measured on this machine at 80 rpm in
    # 0.1 kg m steps) read at unbalances between its knots. Stated error (README "Spin
    # supervisor"): at most 0.0022 kg m on held-out unbalances 0.15-0.65 kg m; tolerance
    # 0.005 kg m, about twice that (0.55 kg m is not one of the held-out points).
    params = override(NOMINAL, {"load.unbalance_mass": unbalance_kg_m / NOMINAL.load.unbalance_radius})
    estimate = SpinSupervisor().estimate(ripple.measured_ripple(params, speed_rpm=DISTRIBUTION_RPM))
    assert estimate == pytest.approx(unbalance_kg_m, abs=0.005)


SHORT = Program(
    name="supervisor_test",
    segments=(
        Segment(kind="ramp", to_rpm=100.0, duration_s=3.0),
        Segment(kind="hold", speed_rpm=100.0, duration_s=5.0),
        Segment(kind="ramp", to_rpm=400.0, duration_s=4.0),
        Segment(kind="hold", speed_rpm=400.0, duration_s=2.0),
        Segment(kind="coast", duration_s=1.0),
    ),
)
GAINS = {
    "settle_s": 1.0,
    "measure_s": 2.0,
    "ramp_rpm_per_s": 0.0,  # the program's ramps (their steepening: test_the_program_rewrite_is_exact)
    "unbalance_kg_m": [0.0, 0.3],
    "spin_rpm": [1000.0, 200.0],
}


@pytest.mark.parametrize(("unbalance_kg_m", "capped"), [(0.7, True), (0.1, False)])
def test_the_supervisor_caps_the_spin_for_a_large_unbalance_only(unbalance_kg_m, capped):
    # a short run on the nominal machine: the plateau at 80 rpm, decided at 6 s and cut there,
    # the ramp 6-10 s and the spin 10-12 s. The cap table allows 1000 rpm at 0 and 200 rpm
    # from 0.3 kg m, so 0.7 kg m is capped below the program's 400 rpm and 0.1 kg m is not
    params = override(NOMINAL, {"load.unbalance_mass": unbalance_kg_m / 0.2})
    sim = Simulation(params, program=SHORT, controller=SpinSupervisor(**GAINS), sample_dt=0.01)
    table = sim.tables.program
    assert sim.compiled and table is not SHORT.table  # the native path, on the run's own copy
    trajectory = sim.run()
    decision = sim.supervisor.decision()
    assert sim.tables.program is table  # rewritten in place: the callback's pointer holds
    assert decision["time_s"] == pytest.approx(3.0 + 1.0 + 2.0, abs=0.011)
    assert decision["program_top_rpm"] == 400.0
    spin = trajectory["reference_rpm"][(trajectory["time"] > 10.005) & (trajectory["time"] < 11.995)]
    if capped:
        assert decision["estimated_unbalance_kg_m"] > 0.3
        assert decision["spin_rpm"] == 200.0 and np.all(spin == 200.0)
    else:
        assert decision["estimated_unbalance_kg_m"] < 0.2
        assert decision["spin_rpm"] == 400.0 and np.all(spin == 400.0)
    assert decision["time_saved_s"] == pytest.approx(2.0, abs=0.011)  # left as soon as decided
    plateau = trajectory["reference_rpm"][(trajectory["time"] > 3.005) & (trajectory["time"] < 5.995)]
    assert decision["distribution_rpm"] == 80.0 and np.all(plateau == 80.0)
    assert SHORT.table[1, 2] == 5.0  # the scenario's program is untouched
    assert sim.program_as_run.duration_s == pytest.approx(SHORT.duration_s)  # the coast took the cut


def _table(program: Program) -> np.ndarray:
    return program.table.copy()


def _fed(sup: SpinSupervision, *, ripple_rpm: float) -> dict:
    """Samples every 10 ms of a sine about 80 rpm whose eq. 3.13 deviation is ``ripple_rpm``."""
    for k in range(0, 801):
        t = k * 0.01
        sup.on_sample(t, 80.0 + ripple_rpm * math.sqrt(2.0) * math.sin(2 * math.pi * 1.5 * (t - 4.0)))
    return sup.decision()


CALIBRATION = {"calibration_std_rpm": [0.0, 20.0], "calibration_unbalance_kg_m": [0.0, 0.6]}


def test_the_program_rewrite_is_exact():
    # no MuJoCo: the rows the supervisor writes, against the arithmetic done by hand
    table = _table(SHORT)
    sup = SpinSupervision(SpinSupervisor(**{**GAINS, **CALIBRATION, "ramp_rpm_per_s": 40.0}), table)
    assert table[0, 4] == 80.0 and table[1, 3] == 80.0 and table[2, 7] == 80.0  # plateau moved
    d = _fed(sup, ripple_rpm=10.0)
    # 200 samples over 3 whole periods: the mean of sin^2 is 1/2 exactly (round-off only)
    assert d["ripple_std_rpm"] == pytest.approx(10.0, rel=1e-9)
    assert d["estimated_unbalance_kg_m"] == pytest.approx(0.3, rel=1e-9)
    assert d["spin_cap_rpm"] == pytest.approx(200.0, rel=1e-9) and d["spin_rpm"] == pytest.approx(200.0)
    # plateau cut at 6 s (2 s saved), the ramp 80 -> 200 rpm at 40 rpm/s: 3 s, not 4 (1 s)
    assert table[1, 2] == pytest.approx(3.0) and table[2, 0] == pytest.approx(6.0)
    assert table[2, 2] == pytest.approx(3.0) and table[2, 4] == pytest.approx(200.0)
    assert table[3, 0] == pytest.approx(9.0) and table[3, 3] == pytest.approx(200.0) and table[3, 7] == 200.0
    # the final coast got the 3 s, and is braked: a ramp to rest, 200 rpm at 40 rpm/s = 5 s > 4 s
    assert table[4, 0] == pytest.approx(11.0) and table[4, 2] == pytest.approx(4.0)
    assert d["braked"] and table[4, 1] == 2.0 and table[4, 4] == 0.0 and table[4, 7] == 200.0
    assert d["time_saved_s"] == pytest.approx(3.0)
    assert table[:, 0] + table[:, 2] == pytest.approx(np.append(table[1:, 0], 15.0))  # contiguous


def test_a_program_that_ends_on_the_spin_keeps_spinning_to_its_end():
    # the ensembles' program (experiments/programs/ensemble_spin.toml) has no run-down: the
    # time saved goes to the spin, so the motor is not off (coasting through resonance)
    # before the run ends
    program = Program(name="p", segments=SHORT.segments[:4])
    table = program.table.copy()
    d = _fed(
        SpinSupervision(SpinSupervisor(**{**GAINS, **CALIBRATION, "ramp_rpm_per_s": 40.0}), table),
        ripple_rpm=10.0,
    )
    assert d["time_saved_s"] == pytest.approx(3.0) and not d["braked"]
    assert table[3, 1] == 1.0 and table[3, 0] + table[3, 2] == pytest.approx(program.duration_s)


def test_a_cap_at_the_distribution_speed_refuses_the_spin():
    table = _table(SHORT)
    gains = SpinSupervisor(
        **{
            **GAINS,
            **CALIBRATION,
            "ramp_rpm_per_s": 180.0,
            "unbalance_kg_m": [0.0, 0.3],
            "spin_rpm": [1000.0, 60.0],
        }
    )
    d = _fed(SpinSupervision(gains, table), ripple_rpm=10.0)
    assert d["spin_refused"] and d["spin_rpm"] == 0.0 and d["braked"]
    # braked from 80 rpm at 180 rpm/s (0.444 s), then every row coasts (the motor off)
    assert table[2, 1] == 2.0 and table[2, 4] == 0.0 and table[2, 7] == 80.0
    assert table[2, 2] == pytest.approx(80.0 / 180.0) and np.all(table[3:, 1] == 3.0)


def _scenario(**controller):  # noqa: ANN003, ANN202
    data = {
        "name": "t",
        "machine": {"params": "thesis_2002_friction"},
        "program": {
            "segment": [{"kind": s.kind, "duration_s": s.duration_s, **_speed(s)} for s in SHORT.segments]
        },
        "controller": {"kind": "spin_supervisor", **controller},
        "physics": {"timestep_s": 0.00025},
        "run": {"baseline": False},
        "outputs": {"trajectory": False, "recording": False},
    }
    return copy.deepcopy(data)


def _speed(s: Segment) -> dict:
    return {"hold": {"speed_rpm": s.speed_rpm}, "ramp": {"to_rpm": s.to_rpm}}.get(s.kind, {})


def test_scenario_validation_of_the_spin_supervisor():
    scenario = scenario_from_dict(_scenario(settle_s=1.0, measure_s=2.0), where="t", base_dir=None)
    controller = scenario.controller()
    assert isinstance(controller, SpinSupervisor) and controller.measure_s == 2.0
    assert not scenario.kind.passive and not scenario.kind.needs_mr  # a controller, on friction dampers
    with pytest.raises(InputError, match="controller.spin_rpm"):
        scenario_from_dict(
            _scenario(unbalance_kg_m=[0.1, 0.5], spin_rpm=[600.0, 1200.0]), where="t", base_dir=None
        )
    with pytest.raises(InputError, match="controller.calibration_unbalance_kg_m"):
        scenario_from_dict(_scenario(calibration_std_rpm=[0.0, 1.0, 2.0]), where="t", base_dir=None)
    with pytest.raises(InputError, match="controller.cut_plateau"):
        scenario_from_dict(_scenario(cut_plateau=2.0), where="t", base_dir=None)
    with pytest.raises(InputError, match="controller.distribution_rpm"):  # below eq. 3.11's 70 rpm
        scenario_from_dict(_scenario(distribution_rpm=60.0), where="t", base_dir=None)
    with pytest.raises(InputError, match="controller.calibration_std_rpm"):  # default table: 80 rpm
        scenario_from_dict(_scenario(distribution_rpm=90.0), where="t", base_dir=None)
    with pytest.raises(InputError, match="controller.measure_s"):  # settle + measure past the 5 s plateau
        Simulation(NOMINAL, program=SHORT, controller=SpinSupervisor(settle_s=3.0, measure_s=5.0))
    with pytest.raises(InputError, match="10 speed samples"):  # 2 s sampled every 0.5 s
        Simulation(
            NOMINAL, program=SHORT, controller=SpinSupervisor(settle_s=1.0, measure_s=2.0), sample_dt=0.5
        )
    no_plateau = Program(name="p", segments=(Segment(kind="hold", speed_rpm=400.0, duration_s=2.0),))
    with pytest.raises(InputError, match="plateau_rpm"):
        Simulation(NOMINAL, program=no_plateau, controller=SpinSupervisor())


REDISTRIBUTING = {
    **GAINS,
    **CALIBRATION,
    "ramp_rpm_per_s": 40.0,
    "redistribute_attempts": 2.0,
    "redistribute_s": 1.0,
    "distribution_ramp_rpm_per_s": 14.0,
}


def _fed_until_decided(sup: SpinSupervision, ripples: list[float]) -> dict:
    """Samples every 10 ms about 80 rpm, the k-th estimate's window a sine whose eq. 3.13
    deviation is ``ripples[k]``, until the supervisor decides."""
    t = 0.0
    while sup.decision() is None and t < 200.0:
        ripple_rpm = ripples[min(len(sup.attempts), len(ripples) - 1)]
        sup.on_sample(t, 80.0 + ripple_rpm * math.sqrt(2.0) * math.sin(2 * math.pi * 1.5 * t))
        t = round(t + 0.01, 10)
    return sup.decision()


def test_an_over_cap_estimate_redistributes_and_estimates_again():
    # Issue 24: over the cap (0.3 kg m -> 200 rpm < the program's 400), the supervisor leaves
    # the plateau at 6 s for a redistribution, rows inserted exactly: down 80 -> 52 rpm at
    # 40 rpm/s (0.7 s), 1 s at 52 rpm (below the 70 rpm sticking speed), back up at 14 rpm/s
    # (2 s), a new 80 rpm plateau of settle + measure (3 s); the rest of the program moves
    # 6.7 s later, less the 2 s of plateau not run. The second estimate reads under the cap
    # (0.03 kg m -> 910 rpm > 400): it spins at the program's 400 rpm. Arithmetic by hand;
    # the estimates are exact to round-off only where a window holds whole periods.
    table = program_table(SpinSupervisor(**REDISTRIBUTING), SHORT.table)
    assert table.shape[0] == 5 + 2 * ATTEMPT_ROWS and np.all(table[5:, 2] == 0.0)  # spare rows
    sup = SpinSupervision(SpinSupervisor(**REDISTRIBUTING), table)
    d = _fed_until_decided(sup, [10.0, 1.0])
    assert [a["action"] for a in d["attempts"]] == ["redistribute", "spin"] and d["redistributions"] == 1
    assert d["attempts"][0]["time_s"] == pytest.approx(6.0) and d["attempts"][0][
        "spin_cap_rpm"
    ] == pytest.approx(200.0)
    assert d["attempts"][1]["estimated_unbalance_kg_m"] == pytest.approx(0.03, rel=0.02)
    assert d["spin_rpm"] == 400.0 and not d["spin_refused"]
    kinds = table[:, 1].tolist()
    assert kinds[:6] == [2.0, 1.0, 2.0, 1.0, 2.0, 1.0]  # ramp, plateau (cut), down, tumble, up, plateau
    np.testing.assert_allclose(table[1:6, 2], [3.0, 0.7, 1.0, 2.0, 3.0])  # the new plateau cut when decided
    np.testing.assert_allclose(table[2:6, 0], [6.0, 6.7, 7.7, 9.7])
    assert table[3, 3] == 52.0 and table[4, 4] == 80.0 and table[5, 3] == 80.0
    assert sup.added_s == pytest.approx(6.7 + 1e-6 - 2.0)
    assert d["time_s"] == pytest.approx(9.7 + 3.0, abs=0.011)  # the second window's end
    used = used_rows(table)
    assert used.shape[0] == 9 and np.all(table[9:, 0] == pytest.approx(used[-1, 0] + used[-1, 2]))
    assert used[:, 0] + used[:, 2] == pytest.approx(np.append(used[1:, 0], used[-1, 0] + used[-1, 2]))


def test_attempts_run_out_and_the_last_estimate_caps_the_spin():
    # always over the cap: two redistributions, then the third estimate caps the spin at 200 rpm;
    # the first adds 6.7 s less the 2 s of plateau left, the second the whole 6.7 s (its
    # plateau is just the estimate's settle and window)
    table = program_table(SpinSupervisor(**REDISTRIBUTING), SHORT.table)
    sup = SpinSupervision(SpinSupervisor(**REDISTRIBUTING), table)
    d = _fed_until_decided(sup, [10.0])
    assert [a["action"] for a in d["attempts"]] == ["redistribute", "redistribute", "spin"]
    assert d["spin_rpm"] == pytest.approx(200.0, rel=0.02) and d["time_added_s"] == pytest.approx(
        4.7 + 6.7, abs=1e-5
    )
    assert np.count_nonzero(table[:, 2] > 0) == table.shape[0]  # every spare row used


def test_a_redistributing_run_grows_and_the_point_load_stays_where_it_is():
    # The run loop steps on by the time the supervisor added (the program's end moved), and
    # the inserted tumble is in the drive's reference. The point unbalance is glued to the
    # drum: redistributing it changes nothing, so both estimates read the same 0.7 kg m,
    # within 0.05 kg m: this test's short windows (1 s settle, 2 s of samples, against the
    # calibration's 1.5 + 2.25 s) read 0.682 and 0.715 kg m (measured); the spin is capped.
    params = override(NOMINAL, {"load.unbalance_mass": 0.7 / 0.2})
    gains = {
        **GAINS,
        "redistribute_attempts": 1.0,
        "redistribute_s": 1.0,
        "distribution_ramp_rpm_per_s": 14.0,
    }
    sim = Simulation(params, program=SHORT, controller=SpinSupervisor(**gains), sample_dt=0.01)
    trajectory = sim.run()
    d = sim.supervisor.decision()
    assert [a["action"] for a in d["attempts"]] == ["redistribute", "spin"]
    assert [a["estimated_unbalance_kg_m"] for a in d["attempts"]] == pytest.approx([0.7, 0.7], abs=0.05)
    assert d["spin_rpm"] == 200.0
    assert trajectory["time"][-1] == pytest.approx(SHORT.duration_s + d["time_added_s"], abs=0.011)
    tumble = (trajectory["time"] > 7.0 + 0.005) & (trajectory["time"] < 8.0 - 0.005)  # 6 s + 1 s down
    assert np.all(trajectory["reference_rpm"][tumble] == 52.0)
    assert sim.program_as_run.duration_s == pytest.approx(SHORT.duration_s + d["time_added_s"])
    # every estimate beside the unbalance measured then: a point mass's m_u, 3.5 kg x 0.2 m
    estimates = sections.unbalance_metrics(trajectory, params, d)["unbalance"]["estimates"]
    assert [e["action"] for e in estimates] == ["redistribute", "spin"]
    assert [e["measured_kg_m"] for e in estimates] == pytest.approx([0.7, 0.7], rel=1e-9)
