"""The unbalance a distribution leaves (issue 24): the statistics and figure of a lump-seed
sweep, checked on a fabricated sweep directory whose numbers are known (no simulation)."""

from __future__ import annotations

import csv
import json
import math

import pytest

from washsim3d.viz import unbalance_distribution as dist


def _sweep(tmp_path, measured, estimated, counts=None):
    """A sweep directory with one finished run per seed (and one stopped run, left out)."""
    counts = counts or [12] * len(measured)
    rows = []
    for seed, (m, e, n) in enumerate(zip(measured, estimated, counts, strict=True)):
        run_id = f"r{seed}"
        (tmp_path / run_id).mkdir()
        summary = {
            "unbalance": {"unbalance_at_estimate_kg_m": m, "unbalance_at_estimate_axial_m": 0.01 * seed},
            "supervisor": {"estimated_unbalance_kg_m": e, "spin_rpm": 0.0},
        }
        (tmp_path / run_id / "summary.json").write_text(json.dumps(summary))
        rows.append({"run_id": run_id, "load.lump_seed": seed, "load.lump_count": n, "status": "ok"})
    rows.append({"run_id": "stopped", "load.lump_seed": 99, "load.lump_count": 12, "status": "diverged"})
    with (tmp_path / "results.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return tmp_path


def test_statistics_over_the_seeds_match_a_hand_computation(tmp_path):
    # measured 0.1, 0.2, 0.3, 0.4; estimated each 0.05 low but the last (0.1 high):
    # errors -0.05, -0.05, -0.05, +0.1: bias -0.0125, RMS sqrt((3 x 0.0025 + 0.01) / 4)
    rows = dist.sweep_rows(_sweep(tmp_path, [0.1, 0.2, 0.3, 0.4], [0.05, 0.15, 0.25, 0.5]))
    assert [r["seed"] for r in rows] == [0, 1, 2, 3]  # the stopped run is not a result
    s = dist.statistics(rows)
    assert s["runs"] == 4 and s["magnitude_kg_m"]["median"] == pytest.approx(0.25)
    assert s["magnitude_kg_m"]["max"] == 0.4 and s["axial_m"]["max"] == pytest.approx(0.03)
    e = s["estimator"]
    assert e["bias_kg_m"] == pytest.approx(-0.0125)
    assert e["rms_error_kg_m"] == pytest.approx(math.sqrt((3 * 0.0025 + 0.01) / 4))
    assert e["max_abs_error_kg_m"] == pytest.approx(0.1)


def test_a_grid_over_another_key_gives_a_row_and_a_series_each(tmp_path):
    rows = dist.sweep_rows(
        _sweep(tmp_path, [0.1, 0.2, 0.3, 0.4], [0.1, 0.2, 0.3, 0.4], counts=[6, 6, 24, 24])
    )
    lines = dist.table(rows)
    assert (
        len(lines) == 4
        and "load.lump_count = 6 | 2 |" in lines[2]
        and "load.lump_count = 24 | 2 |" in lines[3]
    )
    assert "+0.000 / 0.000 / 0.000" in lines[2]  # a perfect estimator
    png = dist.figure(rows, tmp_path / "f.png", title="t")
    assert png.stat().st_size > 10_000
