"""``washsim3d check`` (issue 22, item 3): the design rules with their sources, one row each,
exit 1 when one fails, 2 on bad input."""

from __future__ import annotations

import json
import re

import pytest
from conftest import EXPERIMENTS

from washsim3d import cli
from washsim3d.inputs.programs import load_program
from washsim3d.machine.parameter_sets import parameter_set
from washsim3d.studies import check

KEYS = {"rule", "ok", "value", "limit", "unit", "detail"}
NOMINAL = EXPERIMENTS / "walk_nominal.toml"
OLD_NOMINAL = EXPERIMENTS / "walk_thesis_2002_friction.toml"
"""The main job until 2026-12 (thesis_2002_friction at the rated unbalance), kept as the
failing example."""


def _check(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, list[dict]]:
    code = cli.main(["check", *argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


def _row(rows: list[dict], rule: str) -> dict:
    return next(r for r in rows if r["rule"] == rule)


@pytest.fixture(scope="module")
def friction_rows() -> list[dict]:
    """The rows of thesis_2002_friction on the default program (computed once: ~3 s)."""
    return check.check(parameter_set("thesis_2002_friction"), load_program(check.DEFAULT_PROGRAM))


def test_rows_have_the_six_keys_and_name_a_source(friction_rows):
    for row in friction_rows:
        assert KEYS <= set(row), row
        assert isinstance(row["ok"], bool) and row["detail"]
    sources = {  # what each rule's detail names as its source
        "modes": ("US 8,695,381",),
        "sliding": ("Tuerkay & Taspinar",),
        "clearance": ("bumper_free_clearance",),
        "level": ("thesis", "Tuerkay 1995"),
    }
    for prefix, names in sources.items():
        mine = [r for r in friction_rows if r["rule"].startswith(prefix)]
        assert mine and all(any(n in r["detail"] for n in names) for r in mine), prefix


def test_todays_friction_machine_fails_on_its_stuck_mode_at_the_plateau(capsys):
    """thesis_2002_friction exits 1, and the failing stuck-state row at the 100 rpm plateau names
    the yaw mode near the review's 98.7 rpm (credibility review section 1; within 5 %: the
    gasket is linearised at the resonance stroke here, 95.8 rpm measured, see
    test_modes_state) and its distance below 20 %."""
    code, rows = _check(capsys, ["--params", "thesis_2002_friction"])
    assert code == 1
    row = _row(rows, "modes clear of plateaus: stuck, distribution 100 rpm")
    assert not row["ok"] and row["value"] < check.MODE_SEPARATION
    rpm = float(re.search(r"= ([\d.]+) rpm", row["detail"]).group(1))
    assert rpm == pytest.approx(98.7, rel=0.05)
    assert "yaw" in row["detail"]
    # the describing state's yaw mode (91.4 rpm, review section 1) fails the plateau too
    assert not _row(rows, "modes clear of plateaus: describing, distribution 100 rpm")["ok"]


def test_the_sliding_margin_is_the_one_twins(friction_rows):
    """The sliding rows are sdof.steady_state at the rated unbalance (the describing function for
    this friction machine): 1e-12, the same function."""
    from washsim3d import sdof

    p = check.rated(parameter_set("thesis_2002_friction")).to_sdof()
    for rpm in (52.0, 100.0, 1000.0):
        twin = sdof.steady_state(rpm * sdof.RPM, p)
        kind = {52.0: "tumble", 100.0: "distribution", 1000.0: "spin"}[rpm]
        rule = f"sliding margin (eq. 2.14): {kind} {rpm:g} rpm"
        assert _row(friction_rows, rule)["value"] == pytest.approx(float(twin.f_rsf_n), rel=1e-12)


def test_a_set_flips_the_rule_it_changes(capsys, friction_rows):
    """A smaller rated unbalance (0.5 kg m) brings the worst amplitude + 5 mm under the side
    walls' 30 mm (27.8 -> 12.3 mm twin peak): the cabinet_left row flips to ok; a slick floor
    (mu 0.15) flips the spin's sliding margin to a failure."""
    assert not _row(friction_rows, "clearance: cabinet_left")["ok"]
    _, rows = _check(capsys, ["--params", "thesis_2002_friction", "--set", "load.rated_unbalance=0.5"])
    assert _row(rows, "clearance: cabinet_left")["ok"]
    assert _row(friction_rows, "sliding margin (eq. 2.14): spin 1000 rpm")["ok"]
    _, rows = _check(capsys, ["--params", "thesis_2002_friction", "--set", "floor.friction=0.15"])
    assert not _row(rows, "sliding margin (eq. 2.14): spin 1000 rpm")["ok"]


def test_a_component_level_outside_its_range_warns_without_failing(capsys):
    """200 N per damper is above the published 44-150 N: flagged (``warning``), still ok."""
    _, rows = _check(capsys, ["--params", "thesis_2002_friction", "--set", "suspension.damper_friction=200"])
    row = _row(rows, "level: friction per damper")
    assert row["ok"] and row["warning"] and row["value"] == 200.0
    assert check.passed([{**row}])  # a warning alone passes


def test_a_scenario_gives_the_machine_floor_and_program(capsys):
    """walk_thesis_2002_friction.toml: mu 0.3 from its [floor] (the sliding margin at 100 rpm is mu W - ...
    lower than on the parameter set's mu 0.4 by 0.1 x 77 x 9.81 = 75.5 N exactly, since the
    twin sticks there and F_ver does not depend on mu), its program's plateaus."""
    code, rows = _check(capsys, [str(OLD_NOMINAL)])
    assert code == 1
    _, default = _check(capsys, ["--params", "thesis_2002_friction"])
    rule = "sliding margin (eq. 2.14): distribution 100 rpm"
    assert _row(default, rule)["value"] - _row(rows, rule)["value"] == pytest.approx(
        0.1 * 77.0 * 9.81, rel=1e-9
    )
    assert {r["rule"].rsplit(": ", 1)[-1] for r in rows if r["rule"].startswith("sliding")} == {
        "tumble 52 rpm",
        "distribution 100 rpm",
        "spin 1000 rpm",
    }


def test_every_rule_holding_exits_0(capsys, monkeypatch):
    """Exit 0 when every row is ok (warnings included): the gate a passing machine sees."""
    rows = [
        {"rule": "r", "ok": True, "value": 1.0, "limit": 0.5, "unit": "1", "detail": "d", "warning": True}
    ]
    monkeypatch.setattr(check, "check", lambda params, program: rows)
    assert cli.main(["check", "--params", "thesis_2002"]) == 0
    assert "every rule holds; 1 warning(s)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--params", "nope"], "--params = 'nope'"),
        (["--params", "thesis_2002", "--set", "load.rated_unbalance=-1"], "load.rated_unbalance"),
        (["--params", "thesis_2002", "--set", "load.rated_unbalance"], "PATH=VALUE"),
        (
            ["--params", "thesis_2002", "--set", "suspension.spring_stiffness=1"],
            "suspension.spring_stiffness",
        ),
        (["--params", "thesis_2002", "--set", "drum.transverse_inertia=1e-12"], "compiles"),
        (["no_such_scenario.toml"], "no_such_scenario.toml"),
        ([str(NOMINAL), "--params", "thesis_2002"], "--params"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["check", *argv])
    out, err = capsys.readouterr()
    assert code == cli.EXIT_INPUT, err
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and "Traceback" not in err
    assert fragment in lines[0], lines[0]


def test_without_a_scenario_or_params_the_main_jobs_machine_is_checked(capsys):
    from washsim3d.inputs.main_job import main_machine

    assert cli.main(["check", "--json"]) == 0  # the designed machine passes its rules
    rows = json.loads(capsys.readouterr().out)
    assert rows and all(r["machine"] == main_machine() for r in rows)


def test_plateaus_of_the_default_program():
    """Tumble 52, distribution 100, spin 1000 rpm (experiments/programs/default_1000.toml);
    the ramps and the coast are passed through, not held."""
    stops = check.plateaus(load_program(check.DEFAULT_PROGRAM))
    assert [(s.kind, s.speed_rpm) for s in stops] == [
        ("tumble", 52.0),
        ("distribution", 100.0),
        ("spin", 1000.0),
    ]


def test_the_main_jobs_machine_passes_every_rule(capsys):
    """Issue 22: `washsim3d check experiments/walk_nominal.toml` exits 0 on the designed
    machine (thesis_2002_designed): every mode with zeta < 0.2 at least 20 % from 52, 100 and
    1000 rpm in both states, F_rsf >= 50 N at the rated 0.7 kg m, every clearance above the
    rated resonance amplitude + 5 mm, and the component levels in range."""
    code, rows = _check(capsys, [str(NOMINAL)])
    assert code == 0, [r["rule"] for r in rows if not r["ok"]]
    assert all(r["ok"] and not r.get("warning") for r in rows)
    # the design's margin is 20.8 % (the stuck-state yaw at 79.2 rpm, zeta 0.199, against the
    # 100 rpm plateau): the fore-aft and yaw modes share the 62.4-80 rpm window between the tumble
    # and the distribution, so the rule holds with under 1 % to spare (the README says so)
    nearest = min(r["value"] for r in rows if r["rule"].startswith("modes clear"))
    assert 0.2 <= nearest < 0.25
