"""Figures are drawn from saved data, and the data is the SDOF module's own."""

from __future__ import annotations

import numpy as np
import pytest

from washsim3d import sdof
from washsim3d.machine.params import SdofParams
from washsim3d.viz import figures

pytestmark = pytest.mark.skipif(
    not figures.have_matplotlib(), reason="matplotlib (figures extra) not installed"
)


def test_thesis_figures_from_saved_data(tmp_path):
    data = figures.sdof_figure_data(tmp_path / "curves.npz")
    made = figures.thesis_figures(data, tmp_path)
    assert {p.name for p in made} >= {
        "fig_2_6.png",
        "fig_2_10.png",
        "fig_2_14.png",
        "fig_3_1.png",
        "fig_5_2.png",
    }
    assert all(p.stat().st_size > 10_000 for p in made)
    saved = np.load(data)
    # the saved curve is eq. 2.5 itself (Fig. 2.12, c = 750)
    i = 500
    expected = sdof.amplitude(saved["rpm"][i] * sdof.RPM, SdofParams(damping=750.0))
    assert saved["x_c750"][i] == pytest.approx(expected, rel=1e-12)


def test_optimum_damping_keeps_the_margin():
    # Thesis section 2.5: amplitude minimised subject to F_rsf >= 50 N: wherever the
    # optimum is below the upper bound, the constraint is active (F_rsf = 50 N within 1e-6).
    p = SdofParams()
    w = np.array([300.0, 600.0, 1000.0, 1400.0]) * sdof.RPM
    c = sdof.optimum_damping(w, p)
    for wi, ci in zip(w, c, strict=True):
        f = sdof.resistive_sliding_force(wi, SdofParams(damping=ci))
        assert f >= 50.0 - 1e-6
        if ci < 3000.0:
            assert f == pytest.approx(50.0, abs=1e-6)


def test_validation_figure_from_saved_comparison(tmp_path):
    import json

    from washsim3d.machine.parameter_sets import thesis_2002
    from washsim3d.studies.validate_sdof import run_ladder

    rows = run_ladder(thesis_2002(), speeds_rpm=(180.0, 600.0), configurations=("vertical",), settle_s=2.0)
    saved = tmp_path / "validate_sdof.json"
    saved.write_text(json.dumps([r.as_dict() for r in rows]))
    path = figures.validation_figure(saved, tmp_path)
    assert path.exists() and path.stat().st_size > 10_000


def test_pareto_front_of_the_walk_amplitude_figure():
    # Non-dominated points (lower is better in both): exact set logic, no tolerance.
    from washsim3d.viz.ensemble_figures import pareto_front

    xs = [25.4, 26.2, 28.9, 29.0, 37.6, 28.9]
    ys = [529.0, 107.0, 21.6, 152.0, 83.0, 21.6]
    # 3 (29.0, 152) is beaten by 1; 4 (37.6, 83) by 2; 2 and 5 tie exactly, so neither beats the other
    assert pareto_front(xs, ys) == [0, 1, 2, 5]
    assert pareto_front([1.0], [1.0]) == [0]


def test_walk_amplitude_figure_is_written_with_every_controller(tmp_path):
    from washsim3d.viz.ensemble_figures import walk_amplitude_figure

    def stats(name: str, walk: float, amp: float, spin: float, stopped: int = 0) -> dict:
        return {"controller": name, "walk_p90_m": walk, "peak_amplitude_p90_m": amp,
                "spin_rpm_mean": spin, "stopped": [{}] * stopped}  # fmt: skip

    rows = [stats("a", 0.1, 0.03, 1000), stats("b", 0.02, 0.029, 1000, 1), stats("c", 0.003, 0.014, 188)]
    rows.append(
        {"controller": "none finished", "walk_p90_m": None, "peak_amplitude_p90_m": None, "stopped": []}
    )
    out = walk_amplitude_figure(rows, tmp_path / "w.png", title="t")
    assert out == tmp_path / "w.png" and out.stat().st_size > 10_000


def _walking_run(n: int = 2001):
    """A synthetic run: a tumble, then a plateau on which the cabinet walks 0.3 m, the tub
    shaking +-20 mm throughout."""
    from washsim3d.analysis import sections
    from washsim3d.inputs.programs import program_from_dict
    from washsim3d.trajectory import Trajectory

    time = np.linspace(0.0, 20.0, n)
    walk = np.clip(time - 10.0, 0.0, None) * 0.03
    zeros = np.zeros_like(time)
    signals = {
        "time": time,
        "cabinet_position_m": np.column_stack([walk, zeros, zeros]),
        "cabinet_yaw_rad": 0.01 * walk,
        "tub_displacement_m": np.column_stack([zeros, 0.02 * np.sin(20 * time), 0.02 * np.cos(20 * time)]),
        "drum_speed_rpm": np.where(time < 10.0, 50.0, 100.0),
        "reference_rpm": np.where(time < 10.0, 50.0, 100.0),
    }
    program = program_from_dict(
        {
            "segment": [
                {"kind": "hold", "speed_rpm": 50.0, "duration_s": 10.0},
                {"kind": "hold", "speed_rpm": 100.0, "duration_s": 10.0},
            ]
        }
    )
    t = Trajectory(signals)
    return t, sections.by_segment(t, program, strike_times=[3.0, 12.0, 15.0])


def test_segments_carry_walk_path_yaw_and_strikes():
    _, rows = _walking_run()
    assert [r["strikes"] for r in rows] == [1, 2]
    assert rows[0]["walk_m"] == pytest.approx(0.0, abs=1e-12)
    assert rows[1]["walk_m"] == pytest.approx(0.3, rel=1e-9) and rows[1]["path_m"] == pytest.approx(
        0.3, rel=1e-9
    )
    assert rows[1]["yaw_rad"] == pytest.approx(0.003, rel=1e-9)
    assert rows[1]["max_f_ver_n"] is None  # no suspension force signal in this run


def test_run_walk_figure_is_drawn_with_its_segments(tmp_path):
    t, rows = _walking_run()
    path = figures.run_walk_figure(t, {"scenario": "synthetic", "walk_by_segment": rows}, tmp_path / "w.png")
    assert path.stat().st_size > 20_000
