"""Smoke runs of the two study commands of issue 6 (their numbers are reported in the
README from full runs, never asserted here: timings on a shared machine are noise)."""

from __future__ import annotations

import pytest

from washsim3d.inputs.scenario import scenario_from_dict
from washsim3d.studies.bench import STAGES, TARGETS, BareReplay, case_profile, run_bench
from washsim3d.studies.step_study import CRITERION, QUANTITIES, step_study


def test_bench_quick_reports_every_step_key_and_replays_the_same_motion():
    # BareReplay.run raises if the callback-free replay leaves the full run's motion, so a
    # finished bench means the bare side stepped the very same states (bit for bit)
    result = run_bench(repeats=1, quick=True)
    for key in ("bare_us_per_step", "full_us_per_step", "ratio_full_over_bare", "realtime_factor"):
        assert result[key] > 0
    assert result["ratio_min"] <= result["ratio_full_over_bare"] <= result["ratio_max"]
    assert set(result["targets_met"]) <= set(TARGETS)


def test_case_profile_splits_the_whole_case_and_the_whole_step():
    # the shares are of one wall clock, the stages of MuJoCo's own step timer: each set adds
    # up to its whole (the step's "other" is what the stage timers leave: callback, sensors)
    result = case_profile(duration_s=1.0)
    shares = [result[f"case_{part}_share"] for part in ("mj_step", "sampling", "summary")]
    assert all(share > 0 for share in shares) and sum(shares) == pytest.approx(1.0)
    stages = result["case_step_us_by_stage"]
    assert set(stages) == {*(name.lower() for name in STAGES), "other"}
    assert all(stages[name.lower()] > 0 for name in STAGES)
    assert sum(stages.values()) == pytest.approx(result["case_us_per_step"])


SHORT = {
    "name": "short_step",
    "load": {"unbalance_kg": 2.0},
    "floor": {"mu": 0.15},
    "program": {
        "segment": [
            {"kind": "ramp", "to_rpm": 300.0, "duration_s": 1.5},
            {"kind": "hold", "speed_rpm": 300.0, "duration_s": 1.0},
        ]
    },
    "run": {"baseline": False},
    "outputs": {"recording": False, "trajectory": False},
}


def test_replay_of_a_mr_run_is_exact():
    # the bench's bare side on its own: logged controls through mujoco.rollout land on
    # the full run's states (it raises otherwise)
    scenario = scenario_from_dict(
        {
            **SHORT,
            "machine": {"set": {"suspension.damper_kind": "mr"}},
            "controller": {"kind": "skyhook_on_off"},
        },
        where="test",
        base_dir=None,
    )
    replay = BareReplay(scenario)
    assert replay.run() > 0 and replay.steps == 5 * replay.chunk  # 2.5 s in 0.5 s chunks


def test_step_study_compares_each_step_with_a_finer_one():
    scenario = scenario_from_dict(SHORT, where="test", base_dir=None)
    result = step_study(scenario, timesteps=(1e-3,), refinement=4)
    (row,) = result["rows"]
    assert row["reference_timestep_s"] == pytest.approx(2.5e-4)
    for q in QUANTITIES:
        expected = abs(row[q] - row[f"reference_{q}"]) / abs(row[f"reference_{q}"])
        assert row[f"error_{q}"] == pytest.approx(expected)
    assert row["converged"] == all(row[f"error_{q}"] < result["tolerance"] for q in CRITERION)


def test_bench_kinds_reads_the_kinds_and_gives_active_ones_what_they_need():
    from washsim3d.control.registry import CONTROLLERS
    from washsim3d.errors import InputError
    from washsim3d.inputs.scenario import load_scenario
    from washsim3d.studies import bench_kinds as bk

    assert bk.parse_kinds("all") == CONTROLLERS
    assert bk.parse_kinds("passive, repetitive") == ("passive", "repetitive")
    with pytest.raises(InputError, match="--kinds"):
        bk.parse_kinds("passive,fuzzy")
    base = load_scenario(bk.BENCH_SCENARIO)
    active = bk.kind_scenario(base, "repetitive", duration_s=2.0)
    assert active.params.suspension.damper_kind == bk.ACTIVE_DAMPER
    assert active.params.physics.timestep == active.controller().ctrl_dt
    semi = bk.kind_scenario(base, "groundhook", duration_s=2.0)
    assert semi.params.suspension.damper_kind == "mr" and semi.control.kind == "groundhook"


def test_bench_kinds_smoke_replays_an_active_run():
    # the compiled repetitive law's run, replayed by the bare engine bit for bit (BareReplay
    # raises otherwise); no timing is asserted
    from washsim3d.studies.bench_kinds import kind_costs, kinds_table

    result = kind_costs(["repetitive"], repeats=1, duration_s=1.0)
    (row,) = result["kinds"]
    assert row["kind"] == "repetitive" and row["ratio_full_over_bare"] > 0
    assert len(kinds_table(result)) == 4
