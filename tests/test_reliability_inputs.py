"""Issue 27, F9/F15/F16 (and F5's sibling): every value checked before arithmetic, one line.

Bad input exits 2 with one line naming the field, the value and what is allowed; main gave
tracebacks (exit 1) for a ``ctrl_dt_s`` of nan, inf, a string or a list (F9), misworded
messages (F15) and meaningless rig numbers for accepted absurd inputs (F16).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from washsim3d import cli

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "experiments" / "ensembles" / "tiny.toml"
TINY_DESIGN = ROOT / "experiments" / "designs" / "tiny_mr_schedule.toml"


def _one_line(capsys, argv: list[str]) -> str:
    code = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("value", ["nan", "inf", '"0.001"', "[0.001]", "-inf", "true"])
def test_f9_a_controller_files_bad_ctrl_dt_s_is_one_line(tmp_path, capsys, value):
    # F9: evaluate.machine_changes did round(period / step) before the scenario rules.
    path = tmp_path / "ctl.toml"
    path.write_text(f'name = "af"\n[controller]\nkind = "acceleration_feedback"\nctrl_dt_s = {value}\n')
    line = _one_line(
        capsys,
        ["evaluate", "--controllers", str(path), "--ensemble", str(TINY), "--cases", "1",
         "--out", str(tmp_path / "out")],
    )
    assert "controller.ctrl_dt_s" in line and "control period" in line, line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["nan", '"0.001"', "[0.001]"])
def test_f9_a_designs_bad_fixed_ctrl_dt_s_is_one_line(tmp_path, capsys, value):
    # F9, in a design's [fixed]
    spec = tmp_path / "af.toml"
    spec.write_text(
        f'name = "af"\nensemble = "{TINY}"\nkind = "acceleration_feedback"\ntrials = 1\n'
        f"[parameters]\ngain = [40.0, 380.0]\n[fixed]\nctrl_dt_s = {value}\n"
    )
    line = _one_line(capsys, ["design", str(spec), "--out", str(tmp_path / "out")])
    assert "fixed.ctrl_dt_s" in line, line
