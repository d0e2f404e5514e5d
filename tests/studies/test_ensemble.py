"""Ensembles, ``washsim3d evaluate`` and ``washsim3d design`` (issue 16, parts 1 and 2).

The draws are checked against their own definition (numpy.random.default_rng([seed, case])
per case, uniform over the file's ranges); the statistics against a hand computation on a
fake table (numpy.percentile's linear interpolation, the definition washsim3d.studies.evaluate
states); the commands end to end on the 2-case tiny ensemble (a 3 s program) and 2 trials.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from washsim3d.analysis import paired
from washsim3d.errors import InputError
from washsim3d.inputs.ensemble import load_ensemble
from washsim3d.studies import evaluate

ENSEMBLES = ROOT / "experiments" / "ensembles"
TINY = ENSEMBLES / "tiny.toml"
TINY_DESIGN = ROOT / "experiments" / "designs" / "tiny_mr_schedule.toml"


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "washsim3d", *args],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
        env=env,
    )


# --- the draw ---------------------------------------------------------------------------------


def test_draw_is_deterministic_by_seed_and_within_ranges():
    a = load_ensemble(ENSEMBLES / "training.toml")
    b = load_ensemble(ENSEMBLES / "training.toml")
    assert [c.changes for c in a.cases] == [c.changes for c in b.cases]
    other = load_ensemble(ENSEMBLES / "training.toml", seed=a.seed + 1)
    assert all(x.changes != y.changes for x, y in zip(a.cases, other.cases, strict=True))
    # a case does not depend on how many are drawn: --cases 3 is the first 3
    first = load_ensemble(ENSEMBLES / "training.toml", cases=3)
    assert [c.changes for c in first.cases] == [c.changes for c in a.cases[:3]]
    radius = a.base.params.load.unbalance_radius
    nominal = a.base.params
    for case in a.cases:
        d, ch = case.drawn, case.changes
        assert 0.1 <= d["unbalance_kg_m"] <= 0.7 and -0.12 <= d["unbalance_axial_m"] <= 0.12
        assert 0.3 <= d["floor_mu"] <= 0.5 and ch["floor.mu"] == d["floor_mu"]
        # 6 significant digits are kept (ensemble._sig): the relative rounding is <= 5e-6
        assert ch["load.unbalance_kg"] * radius == pytest.approx(d["unbalance_kg_m"], rel=1e-5)
        sign = {"front": 1, "rear": -1, "middle": 0}[ch["load.unbalance_position"]]
        assert sign * ch["machine.set.load.unbalance_axial_offset"] == pytest.approx(d["unbalance_axial_m"])
        for path, half in (("suspension.spring_stiffness", 0.10), ("tub.shell_mass", 0.05)):
            factor = d[f"spread.{path}"]
            assert 1 - half <= factor <= 1 + half
            group, name = path.split(".")
            base = getattr(getattr(nominal, group), name)
            assert ch[f"machine.set.{path}"] == pytest.approx(base * factor, rel=1e-5)
        # the draw's definition: default_rng([seed, index]), unbalance first
        rng = np.random.default_rng([a.seed, case.index])
        assert d["unbalance_kg_m"] == pytest.approx(rng.uniform(0.1, 0.7), rel=1e-5)
    # every case is an ordinary scenario
    scenario = a.scenario(a.cases[0])
    assert scenario.params.floor.friction == a.cases[0].drawn["floor_mu"]


def test_committed_ensembles_share_ranges_with_other_seeds():
    training = load_ensemble(ENSEMBLES / "training.toml", cases=1)
    held_out = load_ensemble(ENSEMBLES / "held_out.toml", cases=1)
    assert held_out.data.cases >= 32  # issue 16: judged on N >= 32
    assert training.data.seed != held_out.data.seed
    for key in ("scenario", "program", "draw", "spread", "set"):
        assert getattr(training.data, key) == getattr(held_out.data, key)


LOAD_DRAWS = "laundry_dry_kg = [1.0, 6.0]\nwater_content = [0.5, 1.0]\nlump_count = [8, 16]"


def test_an_ensemble_of_loads_draws_loads_not_unbalances(tmp_path):
    # Issue 24 item 5: with laundry draws each case is a laundry load (its unbalance an
    # outcome): dry mass, water and lump count uniform over the file's ranges (the count a
    # whole number, both ends included), its own lump seed, from default_rng([seed, case])
    # in that order, then the floor; no unbalance is drawn.
    path = _tiny_with(tmp_path, "unbalance_kg_m = [0.1, 0.7]\nunbalance_axial_m = [-0.12, 0.12]", LOAD_DRAWS)
    ensemble = load_ensemble(path, cases=40)
    counts = set()
    for case in ensemble.cases:
        d, ch = case.drawn, case.changes
        assert ch["load.model"] == "laundry" and "load.unbalance_kg" not in ch and "unbalance_kg_m" not in d
        assert 1.0 <= d["laundry_dry_kg"] <= 6.0 and 0.5 <= d["water_content"] <= 1.0
        assert isinstance(d["lump_count"], int) and 8 <= d["lump_count"] <= 16
        counts.add(d["lump_count"])
        rng = np.random.default_rng([ensemble.seed, case.index])
        assert d["laundry_dry_kg"] == pytest.approx(rng.uniform(1.0, 6.0), rel=1e-5)
        load = ensemble.scenario(case).params.load
        assert load.laundry and load.lump_count == d["lump_count"] and load.lump_seed == d["lump_seed"]
    assert len({c.drawn["lump_seed"] for c in ensemble.cases}) == 40
    assert {8, 16} <= counts  # both ends included (the seed is fixed, so this cannot flake)
    again = load_ensemble(path, cases=40)
    assert [c.changes for c in again.cases] == [c.changes for c in ensemble.cases]
    with pytest.raises(InputError) as err:
        load_ensemble(_tiny_with(tmp_path, "unbalance_kg_m = [0.1, 0.7]", "lump_count = [8.5, 12]"))
    assert err.value.field == "draw.lump_count"


def _tiny_with(tmp_path: Path, old: str, new: str) -> Path:
    """The tiny ensemble with one line changed, its paths absolute."""
    text = TINY.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new).replace('"../', f'"{ENSEMBLES}/../'))
    return path


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("floor_mu = [0.3, 0.5]", "floor_mu = [0.5, 0.3]", "draw.floor_mu"),
        ("unbalance_kg_m = [0.1, 0.7]", "unbalance_kg_m = [0.1]", "draw.unbalance_kg_m"),
        ("floor_mu = [0.3, 0.5]", "floor_mus = [0.3, 0.5]", "draw.floor_mus"),
        ("unbalance_axial_m = [-0.12, 0.12]", "unbalance_axial_m = [-0.3, 0.12]", "draw.unbalance_axial_m"),
        ('"cabinet.mass" = 0.05', '"cabinet.mass" = 0.9', 'spread."cabinet.mass"'),
        ('"cabinet.mass" = 0.05', '"floor.friction" = 0.1', 'spread."floor.friction"'),
        ("seed = 7", "seed = -1", "seed"),
    ],
)
def test_bad_ensemble_is_one_error_naming_the_key(tmp_path, old, new, field):
    with pytest.raises(InputError) as err:
        load_ensemble(_tiny_with(tmp_path, old, new))
    assert err.value.field == field


def test_bad_spread_and_cli_exit_2(tmp_path):
    path = _tiny_with(tmp_path, '"cabinet.mass" = 0.05', '"cabinet.mas" = 0.05')
    with pytest.raises(InputError) as err:
        load_ensemble(path)
    assert err.value.field == 'spread."cabinet.mas"'
    out = run_cli("evaluate", "--ensemble", str(path), "--out", str(tmp_path / "o"))
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "cabinet.mas" in out.stderr
    out = run_cli("evaluate", "--ensemble", str(TINY), "--controllers", "passive,nonsense")
    assert out.returncode == 2 and "nonsense" in out.stderr and out.stderr.count("\n") == 1


# --- the statistics ---------------------------------------------------------------------------


def _row(label, case, status="ok", **metrics):
    row = {"controller": label, "case": case, "status": status, "time_s": None, "cause": None}
    row.update({k: metrics.get(k) for k in evaluate.METRICS})
    if status != "ok":
        row.update(time_s=1.5, cause="tub beyond the back wall")
    return row


def test_statistics_match_a_hand_computation():
    walks = [0.001, 0.004, 0.002, 0.010, 0.003]
    amps = [0.02, 0.03, 0.01, 0.05, 0.04]
    rows = [
        _row(
            "a",
            i,
            walk_m=w,
            max_tub_amplitude_m=x,
            strike_count=i,
            max_strike_force_n=100.0 * i,
            f_ver_spin_n=None if i == 0 else 500.0 + i,
        )
        for i, (w, x) in enumerate(zip(walks, amps, strict=True))
    ]
    rows.append(_row("a", 5, status="diverged"))
    rows.append(
        _row(
            "b",
            0,
            walk_m=0.5,
            max_tub_amplitude_m=0.01,
            strike_count=0,
            max_strike_force_n=0.0,
            damper_energy_j=10.0,
            actuator_power_w=2.0,
        )
    )
    rows.append(
        _row(
            "b",
            1,
            walk_m=0.7,
            max_tub_amplitude_m=0.03,
            strike_count=2,
            max_strike_force_n=50.0,
            damper_energy_j=20.0,
            actuator_power_w=4.0,
        )
    )
    a, b = evaluate.statistics(rows)
    assert set(a) == set(evaluate.KEYS)
    assert a["controller"] == "a" and a["cases"] == 5
    # sorted walks 1, 2, 3, 4, 10 mm: median 3 mm; p90 at rank 0.9 * 4 = 3.6: 4 + 0.6 * (10 - 4) = 7.6 mm
    assert a["walk_median_m"] == pytest.approx(0.003, abs=1e-15)
    assert a["walk_p90_m"] == pytest.approx(0.0076, abs=1e-15)
    assert a["walk_max_m"] == 0.010
    # amplitudes 10..50 mm: p90 = 40 + 0.6 * 10 = 46 mm
    assert a["peak_amplitude_p90_m"] == pytest.approx(0.046, abs=1e-15)
    assert a["strikes"] == 0 + 1 + 2 + 3 + 4
    assert a["strike_force_p90_n"] == pytest.approx(300 + 0.6 * 100, abs=1e-9)
    # spin forces of cases 1-4 (case 0 has none): 501..504, p90 at rank 2.7: 503.7
    assert a["spin_f_ver_p90_n"] == pytest.approx(503.7, abs=1e-9)
    assert a["damper_energy_j"] is None and a["actuator_power_w"] is None
    assert a["stopped"] == [
        {"case": 5, "status": "diverged", "time_s": 1.5, "cause": "tub beyond the back wall"}
    ]
    # two cases: the median is the mean, p90 = 0.5 + 0.9 * 0.2
    assert b["walk_median_m"] == pytest.approx(0.6) and b["walk_p90_m"] == pytest.approx(0.68)
    assert b["damper_energy_j"] == pytest.approx(15.0) and b["actuator_power_w"] == pytest.approx(3.0)
    assert b["stopped"] == []
    # walks 1, 2, 3, 4, 10 mm: 4 of the 5 below the 5 mm target; b's 500 and 700 mm: none
    assert a["walk_below_target_fraction"] == pytest.approx(0.8) and b["walk_below_target_fraction"] == 0.0
    assert a["spin_rpm_mean"] is None  # the rows hold no spin speed
    low, high = a["walk_p90_ci_m"]  # a bootstrap interval around the p90, inside the data
    assert 0.001 <= low <= a["walk_p90_m"] <= high <= 0.010
    assert evaluate.statistics(rows)[0]["walk_p90_ci_m"] == [low, high]  # seeded: the same again
    # the cases both finished: 0 and 1 (a stopped in 5, b has no 2-4): a's walks 1, 4 mm,
    # p90 = 1 + 0.9 * 3 = 3.7 mm; b's 500, 700 mm as above
    assert a["common_cases"] == b["common_cases"] == 2
    assert a["walk_p90_common_m"] == pytest.approx(0.0037, abs=1e-15)
    assert a["peak_amplitude_p90_common_m"] == pytest.approx(0.02 + 0.9 * 0.01, abs=1e-15)
    assert b["walk_p90_common_m"] == pytest.approx(0.68)


def test_supervision_statistics_match_a_hand_computation():
    # Issue 24's bar is over the spin a supervisor allowed against the program's top speed:
    # a supervisor that spun 1000, 0 (refused), 1000 and 600 rpm of a 1000 rpm program spun
    # 650 rpm on average, 65 % of the top, refusing one; redistributions 0, 2, 1, 1 (mean 1)
    # adding 0, 26, 13, 13 s (mean 13 s); spin unbalances 0.1-0.4 kg m: median 0.25, p90
    # 0.3 + 0.7 * 0.1 = 0.37 (numpy's linear percentile, rank 0.9 * 3 = 2.7). A controller
    # without a supervisor has none of it.
    rows = []
    for i, (spin, moves, added, mu) in enumerate(
        [(1000.0, 0, 0.0, 0.1), (0.0, 2, 26.0, 0.4), (1000.0, 1, 13.0, 0.2), (600.0, 1, 13.0, 0.3)]
    ):
        row = _row("sup", i, walk_m=0.001, max_tub_amplitude_m=0.01, strike_count=0)
        row.update(
            spin_rpm=spin,
            program_top_rpm=1000.0,
            redistributions=moves,
            time_added_s=added,
            unbalance_spin_kg_m=mu,
        )
        rows.append(row)
    passive_row = _row("passive", 0, walk_m=0.001, max_tub_amplitude_m=0.01, strike_count=0)
    rows.append(passive_row | {"spin_rpm": 1000.0})
    sup, passive = evaluate.statistics(rows)
    assert sup["spin_top_fraction"] == pytest.approx(0.65) and sup["spins_refused"] == 1
    assert sup["redistributions_mean"] == pytest.approx(1.0)
    assert sup["time_added_mean_s"] == pytest.approx(13.0)
    assert sup["unbalance_spin_median_kg_m"] == pytest.approx(0.25)
    assert sup["unbalance_spin_p90_kg_m"] == pytest.approx(0.37)
    assert passive["spin_top_fraction"] is None and passive["spins_refused"] is None
    assert passive["redistributions_mean"] is None and passive["unbalance_spin_median_kg_m"] is None


def test_spin_speed_is_the_supervisors_choice_else_the_plateau():
    # A supervisor's decision names the spin it ran (0: refused); any other run spun at its
    # program's spin plateau (summary spin_rpm).
    assert evaluate._spin_rpm({"spin_rpm": 1000.0, "supervisor": None}) == 1000.0
    assert evaluate._spin_rpm({"spin_rpm": 80.0, "supervisor": {"spin_rpm": 0.0}}) == 0.0
    assert evaluate._spin_rpm({"spin_rpm": 1400.0, "supervisor": {"spin_rpm": 1400.0}}) == 1400.0


# --- end to end -------------------------------------------------------------------------------


def test_evaluate_end_to_end_on_the_tiny_ensemble(tmp_path):
    controller = tmp_path / "mr_one_volt.toml"
    controller.write_text('name = "mr_one_volt"\n[controller]\nkind = "mr_constant"\nvolts = 1.0\n')
    out = tmp_path / "eval"
    args = ("evaluate", "--controllers", f"passive,{controller}", "--ensemble", str(TINY), "--out", str(out))
    done = run_cli(*args, "--workers", "1", "--json")
    assert done.returncode == 0, done.stderr
    stats = json.loads(done.stdout)
    assert [s["controller"] for s in stats] == ["passive", "mr_one_volt"]
    for s in stats:  # the statistics, and the paired comparison with passive (the reference)
        added = set(paired.KEYS) if s["controller"] != "passive" else {"reference"}
        assert set(s) == set(evaluate.KEYS) | added and s["cases"] == 2 and s["stopped"] == []
        assert s["reference"] == "passive"
        assert 0 < s["walk_median_m"] <= s["walk_p90_m"] <= s["walk_max_m"]
    # the statistics are those of the runs' own summaries
    rows = list((out / evaluate.CASES_FILE).read_text().splitlines())
    assert len(rows) == 1 + 4
    walks = []
    for run in sorted(out.glob("passive-*")):
        summary = json.loads((run / "summary.json").read_text())
        walks.append(summary["walk_m"])
        scenario = (run / "scenario.toml").read_text()  # the case, saved with its results
        assert "floor" in scenario and "unbalance_axial_offset" in scenario
    assert stats[0]["walk_max_m"] == pytest.approx(max(walks), rel=1e-12)
    assert (out / "walk_vs_amplitude.png").stat().st_size > 0
    # resumable: nothing runs again
    again = run_cli(*args, "--workers", "1")
    assert again.returncode == 0, again.stderr
    assert "[1]" not in again.stderr


# slow (34 s): design's refused trials (below) run a design in the default suite
@pytest.mark.slow
def test_design_runs_resumes_and_writes_a_runnable_controller(tmp_path):
    from washsim3d.studies import design

    out = tmp_path / "design"
    first = run_cli(
        "design", str(TINY_DESIGN), "--out", str(out), "--trials", "1", "--workers", "1", "--json"
    )
    assert first.returncode == 0, first.stderr
    one = json.loads(first.stdout)
    assert one["trials_complete"] == 1
    # a trial left running by a killed process: asked, its parameters stored, never told
    import optuna

    spec = design.load_spec(TINY_DESIGN)
    study = optuna.load_study(study_name=spec.name, storage=f"sqlite:///{out / 'study.db'}")
    stale = study.ask()
    params = {p.name: stale.suggest_float(p.name, p.low, p.high) for p in spec.parameters}
    second = run_cli("design", str(TINY_DESIGN), "--out", str(out), "--workers", "1", "--json")
    assert second.returncode == 0, second.stderr
    two = json.loads(second.stdout)
    # the file asks for 2 trials: the study continued from 1, finishing the stale trial itself
    assert two["trials_complete"] == 2
    assert [t["number"] for t in two["trials"]] == [0, 1]
    assert two["trials"][0]["params"] == one["trials"][0]["params"]
    assert two["trials"][1]["params"] == pytest.approx(params, rel=1e-12)
    # the objective of each trial, recomputed from its statistics and passive's
    weights = spec.data.objective
    assert two["best_value_m"] == pytest.approx(design.objective(two["best_stats"], two["passive"], weights))
    best = Path(two["controller_toml"])
    ran = run_cli("run", str(best), "--out", str(tmp_path / "best_run"), "--json")
    assert ran.returncode == 0, ran.stderr
    assert json.loads(ran.stdout)["status"] == "ok"


@pytest.mark.parametrize(
    "name",
    ["mr_schedule", "skyhook_on_off", "tiny_mr_schedule", "acceleration_feedback", "sky_ground_hybrid"],
)
def test_committed_design_specs_load(name):
    from washsim3d.studies import design

    spec = design.load_spec(ROOT / "experiments" / "designs" / f"{name}.toml")
    if spec.data.kind == "mr_scheduled":  # issue 16: a schedule of 6-10 knots
        assert 6 <= len(spec.data.schedule.speeds_rpm) <= 10
    assert spec.parameters


def test_a_bad_design_spec_is_one_error(tmp_path):
    from washsim3d.studies import design

    text = TINY_DESIGN.read_text().replace('"../', f'"{TINY_DESIGN.parent}/../')
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("[objective]", "[parameters]\nv_high = [0.0, 2.0]\n[objective]"))
    with pytest.raises(InputError) as err:
        design.load_spec(path)
    assert err.value.field == "parameters.v_high"  # mr_scheduled has no scalar v_high
    path.write_text(text.replace('kind = "mr_scheduled"', 'kind = "passive"'))
    with pytest.raises(InputError) as err:
        design.load_spec(path)
    assert err.value.field == "kind"


def test_design_fixed_gains_go_into_every_trial_and_are_checked(tmp_path):
    # [fixed]: gains every trial holds (an active law's filter, control period and limit)
    from washsim3d.studies import design

    head = f'name = "af"\nensemble = "{TINY}"\nkind = "acceleration_feedback"\ntrials = 1\n'
    head += "[parameters]\ngain = [40.0, 380.0]\n"
    path = tmp_path / "af.toml"
    path.write_text(head + "[fixed]\ntau = 0.001\nctrl_dt_s = 0.00025\nforce_limit_n = 300\n")  # an int too
    spec = design.load_spec(path)
    gains = spec.gains({"gain": 100.0})
    assert gains == {"tau": 0.001, "ctrl_dt_s": 0.00025, "force_limit_n": 300.0, "gain": 100.0}
    changes = spec.entry({"gain": 100.0}, "t").changes
    assert changes["controller.tau"] == 0.001 and changes["controller.ctrl_dt_s"] == 0.00025
    # the period is the physics step too, as in a controller file (not the active default 50 us)
    assert spec.ensemble.scenario(spec.ensemble.cases[0], changes).data.physics.timestep_s == 0.00025
    for bad, field in (("v_high = 1.0", "fixed.v_high"), ("gain = 1.0", "fixed.gain")):
        path.write_text(head + f"[fixed]\n{bad}\n")  # not a gain of the kind; designed already
        with pytest.raises(InputError) as err:
            design.load_spec(path)
        assert err.value.field == field
    path.write_text(head + "[fixed]\ntau = -1.0\n")  # the scenario rules check the values
    with pytest.raises(InputError) as err:
        design.load_spec(path)
    assert "tau" in err.value.field


def test_design_marks_refused_trials_failed_and_completes_the_others(tmp_path):
    # skyhook_on_off's rule v_low <= v_high (scenario_rules) cuts the box [0.5, 2.25]^2 in two
    import optuna

    spec = tmp_path / "sky.toml"
    spec.write_text(
        f'name = "tiny_skyhook"\nensemble = "{TINY}"\nkind = "skyhook_on_off"\ntrials = 2\nseed = 0\n'
        "[parameters]\nv_high = [0.5, 2.25]\nv_low = [0.5, 2.25]\n"
    )
    out = tmp_path / "design"
    done = run_cli("design", str(spec), "--out", str(out), "--workers", "1", "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["trials_complete"] == 2
    study = optuna.load_study(study_name="tiny_skyhook", storage=f"sqlite:///{out / 'study.db'}")
    failed = [t for t in study.trials if t.state == optuna.trial.TrialState.FAIL]
    assert len(failed) == result["trials_failed"] >= 1  # seed 0 draws v_low > v_high first
    for t in study.trials:
        refused = t.params["v_low"] > t.params["v_high"]
        assert refused == (t.state == optuna.trial.TrialState.FAIL)
        if refused:
            assert t.user_attrs["refused"].startswith("controller.v_low")


def test_every_kind_is_a_valid_controller_on_an_ensemble():
    # the machine follows the kind (as compare-controllers): MR dampers for a semi-active law,
    # a physics step dividing an active law's control period
    from washsim3d.control.registry import KINDS

    ensemble = load_ensemble(TINY)
    entries = evaluate.controller_entries(",".join(KINDS), ensemble)
    assert [e.label for e in entries] == list(KINDS)
    for e in entries:
        kind = KINDS[e.kind]
        scenario = ensemble.scenario(ensemble.cases[1], e.changes)
        assert scenario.control.kind == e.kind
        if kind.needs_mr:
            assert scenario.params.suspension.damper_kind == "mr"
        if kind.active:
            period = kind.default_ctrl_dt
            assert round(period / scenario.data.physics.timestep_s) * scenario.data.physics.timestep_s == (
                pytest.approx(period, rel=1e-9)
            )
    # a bare mr_scheduled is one table for every case: designed on the nominal machine
    scheduled = next(e for e in entries if e.kind == "mr_scheduled")
    assert len(scheduled.changes["controller.speeds_rpm"]) == len(scheduled.changes["controller.volts"]) > 1


# slow (issue 23 wave: the suite at 14.5 min on 2 cores): run with pytest -m slow
@pytest.mark.slow
def test_design_batch_runs_trials_together(tmp_path):
    text = (
        TINY_DESIGN.read_text()
        .replace('"../', f'"{TINY_DESIGN.parent}/../')
        .replace("batch = 1 ", "batch = 2 ")
    )
    spec = tmp_path / "batch.toml"
    spec.write_text(text)
    out = tmp_path / "design"
    done = run_cli("design", str(spec), "--out", str(out), "--workers", "1", "--json")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["trials_complete"] == 2
    # one set of runs held both trials: evaluate.csv lists both (2 cases each)
    table = (out / "runs" / evaluate.CASES_FILE).read_text()
    assert table.count("trial0000-") == 2 and table.count("trial0001-") == 2


def test_committed_controller_files_are_accepted_on_the_held_out_ensemble():
    # experiments/controllers/*.toml are what the README's held-out judgement names: each
    # must pass the same check evaluate makes before any run (the scenario rules, on the
    # ensemble's first case), with distinct labels.
    controllers = sorted((ROOT / "experiments" / "controllers").glob("*.toml"))
    assert len(controllers) >= 7
    ensemble = load_ensemble(ROOT / "experiments" / "ensembles" / "held_out.toml")
    entries = evaluate.controller_entries(",".join(str(p) for p in controllers), ensemble)
    assert [e.label for e in entries] == [p.stem for p in controllers]


def test_fast_program_ensemble_is_the_held_out_cases_on_the_supervisors_fixed_cap_program():
    # experiments/ensembles/held_out_fast_program.toml judges damper laws on the program the
    # spin supervisor runs with a fixed 1000 rpm cap (docs/topics/which-control.md): the
    # same 32 drawn cases as held_out.toml, and a program that is the supervisor's defaults
    # applied to ensemble_spin.toml (80 rpm distribution, cut after settle + measure, ramps at
    # ramp_rpm_per_s, the saved time spent spinning, the same 68 s). Exact up to float sums.
    from washsim3d.control.supervision import SpinSupervisor

    held = load_ensemble(ENSEMBLES / "held_out.toml")
    fast = load_ensemble(ENSEMBLES / "held_out_fast_program.toml")
    assert [(c.changes, c.drawn) for c in fast.cases] == [(c.changes, c.drawn) for c in held.cases]
    sup = SpinSupervisor()
    ramp_in, plateau, ramp, spin = fast.base.program.segments
    original = held.base.program.segments
    assert (ramp_in.to_rpm, ramp_in.duration_s) == (sup.distribution_rpm, original[0].duration_s)
    assert (plateau.speed_rpm, plateau.duration_s) == (sup.distribution_rpm, sup.settle_s + sup.measure_s)
    assert ramp.to_rpm == spin.speed_rpm == original[3].speed_rpm == 1000.0
    assert (ramp.to_rpm - sup.distribution_rpm) / ramp.duration_s == pytest.approx(
        sup.ramp_rpm_per_s, rel=1e-12
    )
    total = sum(s.duration_s for s in fast.base.program.segments)
    assert total == pytest.approx(sum(s.duration_s for s in original), abs=1e-9)


def test_p90_interval_matches_the_asymptotic_quantile_interval():
    # Asymptotic theory of a sample quantile (e.g. Serfling 1980, 2.3.3): the p-quantile of n
    # draws is normal with sd sqrt(p (1 - p) / n) / f(x_p). For 2000 standard normal draws,
    # p = 0.9: x_p = 1.2816, f(x_p) = 0.1755, sd = 0.0382, a 90 % interval +-1.645 sd =
    # +-0.0629. The bootstrap estimates the same width; 20 % allows its own sampling
    # error at 4000 resamples and n = 2000 (measured: 7 % off).
    rng = np.random.default_rng(3)
    values = list(rng.normal(size=2000))
    low, high = evaluate.p90_interval(values)
    assert (high - low) / 2 == pytest.approx(0.0629, rel=0.2)
    assert low < float(np.percentile(values, 90)) < high
    assert evaluate.p90_interval([0.004] * 5) == [0.004, 0.004]  # no spread
    assert evaluate.p90_interval([0.004]) is None


@pytest.mark.parametrize(
    ("name", "timestep", "dampratio"),
    [
        ("held_out_step05", 0.0005, 1.0),
        ("held_out_dampratio1", 0.00025, 1.0),
        ("held_out_step0125", 0.000125, 0.5),
        ("held_out_step0125_dampratio1", 0.000125, 1.0),
    ],
)
def test_step_and_foot_variants_draw_the_held_out_cases(name, timestep, dampratio):
    # docs/topics/physics-step.md pairs passive on each variant with passive on held_out.toml
    # (or on another variant) case by case: that needs the very same drawn cases (unbalance,
    # floor, machine spread), only the physics step and the foot contact's damping changed
    base = load_ensemble(ROOT / "experiments" / "ensembles" / "held_out.toml", cases=8)
    variant = load_ensemble(ROOT / "experiments" / "ensembles" / f"{name}.toml", cases=8)
    assert [c.drawn for c in variant.cases] == [c.drawn for c in base.cases]
    first = variant.scenario(variant.cases[0])
    assert first.params.physics.timestep == timestep
    assert first.params.cabinet.foot_contact_dampratio == dampratio
    assert base.scenario(base.cases[0]).params.physics.timestep == 0.00025
    assert base.scenario(base.cases[0]).params.cabinet.foot_contact_dampratio == 0.5
