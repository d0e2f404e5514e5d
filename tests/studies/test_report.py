"""``washsim3d report``: a run's, a sweep's and an evaluation's page holds the numbers of
the directory it was made from (never others), its scenario, its provenance and figures."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from conftest import EXPERIMENTS, SHORT_SCENARIO

from washsim3d.analysis import paired
from washsim3d.cli import main
from washsim3d.errors import InputError
from washsim3d.inputs.scenario import load_scenario
from washsim3d.studies import evaluate, experiment
from washsim3d.studies.report import PAGE, report
from washsim3d.studies.sweep import run_sweep

UNBALANCE_SWEEP = """name = "tiny_unbalance"
scenario = "short.toml"
[grid]
"load.unbalance_kg" = [0.5, 2.0]
"load.unbalance_position" = ["front"]
[set]
"outputs.trajectory" = false
"load.unbalance_radius_m" = 0.2
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A finished run directory: 0.3 s at 60 rpm on the default machine."""
    where = tmp_path_factory.mktemp("report_run")
    (where / "short.toml").write_text(SHORT_SCENARIO)
    experiment.run_scenario(load_scenario(where / "short.toml"), where / "run")
    return where / "run"


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    """A finished two-point unbalance sweep of the same short scenario (in this process)."""
    where = tmp_path_factory.mktemp("report_sweep")
    (where / "short.toml").write_text(SHORT_SCENARIO)
    (where / "sweep.toml").write_text(UNBALANCE_SWEEP)
    run_sweep(where / "sweep.toml", where / "sweep", workers=1)
    return where / "sweep"


def _mm(value: float) -> str:
    return f"{value * 1e3:.3f}"


def test_a_runs_page_holds_its_summary_scenario_provenance_and_figures(run_dir, tmp_path):
    written = report(run_dir, tmp_path / "page")
    assert written["kind"] == "run"
    page = (tmp_path / "page" / PAGE).read_text()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert f"| net walk (start to end) | {_mm(summary['walk_m'])} | mm |" in page
    assert f"| max tub amplitude | {_mm(summary['max_tub_amplitude_m'])} | mm |" in page
    assert f"| strikes (tub on a wall) | {summary['strike_count']} |" in page
    assert summary["provenance"]["mujoco"] in page
    commit = summary["provenance"]["git_commit"]
    assert commit is None or commit in page
    assert (run_dir / "scenario.toml").read_text().strip() in page  # the scenario as run
    assert f"washsim3d report {run_dir} --out {tmp_path / 'page'}" in page  # how to remake it
    segments = summary["walk_by_segment"]
    assert len(segments) == 1 and "| 0 | hold |" in page
    assert written["figures"], "matplotlib is in the dev extra"
    for figure in written["figures"]:
        assert Path(figure).stat().st_size > 0 and f"({Path(figure).name})" in page


def test_a_sweeps_page_has_a_row_per_run_with_its_results(sweep_dir, tmp_path):
    written = report(sweep_dir, tmp_path / "page")
    assert written["kind"] == "sweep"
    page = (tmp_path / "page" / PAGE).read_text()
    rows = list(csv.DictReader((sweep_dir / "results.csv").open()))
    assert len(rows) == 2
    for row in rows:
        cells = f"| {row['load.unbalance_kg']} | {row['load.unbalance_position']} | {row['status']} | "
        assert cells + _mm(float(row["walk_m"])) + " |" in page
    assert "## Walk against unbalance" in page
    assert (tmp_path / "page" / "walk_against_unbalance.png").stat().st_size > 0
    first = json.loads((sweep_dir / rows[0]["run_id"] / "summary.json").read_text())
    assert first["provenance"]["numpy"] in page


def test_an_evaluations_page_has_each_controllers_statistics(tmp_path):
    import washsim3d as ws

    out = tmp_path / "eval"
    tiny = EXPERIMENTS / "ensembles" / "tiny.toml"
    result = ws.evaluate(tiny, "passive,mr_constant", out, cases=2, workers=1)
    written = report(out, tmp_path / "page")
    assert written["kind"] == "evaluation"
    page = (tmp_path / "page" / PAGE).read_text()
    assert [s["controller"] for s in result["statistics"]] == ["passive", "mr_constant"]
    for stats in result["statistics"]:  # the statistics of the runs, read back from evaluate.csv
        assert stats["cases"] == 2
        walks = f"{stats['walk_median_m'] * 1e3:.2f} | {stats['walk_p90_m'] * 1e3:.2f}"
        assert f"| {stats['controller']} | 2 | {walks} |" in page
    # the paired comparison against passive, as evaluate printed it
    assert "\n".join(paired.table(paired.paired(result["cases"], "passive"))) in page
    [entry] = paired.paired(result["cases"], "passive")  # and as a table: difference [interval] (verdict)
    low, high = (v * 1e3 for v in entry["walk_p90_diff_ci_m"])
    verdict = entry["verdict"]["walk_p90_diff_m"]
    cell = f"{entry['walk_p90_diff_m'] * 1e3:+.1f} [{low:+.1f}, {high:+.1f}] ({verdict})"
    assert f"| mr_constant | 2 | {cell} |" in page
    assert (out / evaluate.BASE_FILE).read_text().strip() in page
    assert "## Spin supervision" not in page  # no spin supervisor among these controllers


def test_an_evaluations_page_sets_the_supervisors_spin_beside_the_walk_target():
    # Issue 24's bar, as the page prints it from evaluate.statistics: the spin as a share of
    # the program's top speed, the refusals, the cases under 5 mm, what redistributing cost
    # and the unbalance spun with; a controller without a supervisor gets no row.
    from washsim3d.studies.report import _supervision_table

    base = dict.fromkeys(evaluate.KEYS)
    sup = base | {
        "controller": "sup",
        "cases": 20,
        "spin_rpm_mean": 950.0,
        "spin_top_fraction": 0.95,
        "spins_refused": 1,
        "walk_below_target_fraction": 1.0,
        "redistributions_mean": 0.85,
        "time_added_mean_s": 11.25,
        "unbalance_spin_median_kg_m": 0.1234,
        "unbalance_spin_p90_kg_m": 0.25,
    }
    lines = _supervision_table([base | {"controller": "passive", "cases": 20}, sup])
    assert lines[0] == "## Spin supervision"
    assert "| sup | 20 | 950 | 95% | 1 | 100% | 0.85 | 11.2 | 0.123 / 0.250 |" in lines
    assert not any(line.startswith("| passive") for line in lines)
    assert _supervision_table([base | {"controller": "passive", "cases": 20}]) == []


def test_a_directory_without_results_is_one_line_and_exit_2(tmp_path, capsys):
    with pytest.raises(InputError) as err:
        report(tmp_path)
    assert err.value.field == "RUN_OR_STUDY_DIR"
    assert main(["report", str(tmp_path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "RUN_OR_STUDY_DIR" in lines[0] and "summary.json" in lines[0]
