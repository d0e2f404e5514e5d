"""Issue 27, F9/F15/F16 (and F5's sibling): every value checked before arithmetic, one line.

Bad input exits 2 with one line naming the field, the value and what is allowed; main gave
tracebacks (exit 1) for a ``ctrl_dt_s`` of nan, inf, a string or a list (F9), misworded
messages (F15) and meaningless rig numbers for accepted absurd inputs (F16).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from conftest import ROOT

from washsim3d import cli, commands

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
        [
            "evaluate",
            "--controllers",
            str(path),
            "--ensemble",
            str(TINY),
            "--cases",
            "1",
            "--out",
            str(tmp_path / "out"),
        ],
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


# --- F14: view ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "viewer", [[sys.executable, "-c", "import sys; print('no DISPLAY', file=sys.stderr); sys.exit(1)"],
               ["/nonexistent/rerun"]]
)  # fmt: skip
def test_f14_view_exits_non_zero_when_the_viewer_fails(tmp_path, monkeypatch, capsys, viewer):
    # F14: `env -u DISPLAY washsim3d view RUN` printed rerun's error and exited 0
    (tmp_path / "recording.rrd").write_bytes(b"garbage")
    fake = lambda recording: [*viewer, str(recording)][: len(viewer)]  # noqa: E731
    monkeypatch.setattr(commands, "viewer_command", fake)
    monkeypatch.setenv("DISPLAY", ":0")  # a display the viewer fails on (without one, view says so first)
    line = _one_line(capsys, ["view", str(tmp_path)])
    assert "viewer" in line, line


# --- F15: messages -----------------------------------------------------------------------------


def test_f15_a_bom_is_named(tmp_path, capsys):
    path = tmp_path / "ctl.toml"
    path.write_bytes('\ufeff[controller]\nkind = "passive"\n'.encode())
    argv = ["evaluate", "--controllers", str(path), "--ensemble", str(TINY), "--out", str(tmp_path / "out")]
    line = _one_line(capsys, argv)
    assert "byte-order mark" in line and "Invalid statement" not in line, line


def test_f15_too_many_knots_says_at_most(tmp_path, capsys):
    text = TINY_DESIGN.read_text().replace('"../', f'"{TINY_DESIGN.parent}/../')
    knots = ", ".join(f"{60.0 + 10 * i}" for i in range(21))
    text = text.replace("speeds_rpm = [60.0, 100.0, 140.0, 180.0, 250.0, 1000.0]", f"speeds_rpm = [{knots}]")
    path = tmp_path / "knots.toml"
    path.write_text(text)
    line = _one_line(capsys, ["design", str(path), "--out", str(tmp_path / "out")])
    assert "at most 20 value(s)" in line, line


def test_f15_fixed_volts_of_a_schedule_is_not_listed_as_allowed(tmp_path, capsys):
    text = TINY_DESIGN.read_text().replace('"../', f'"{TINY_DESIGN.parent}/../')
    path = tmp_path / "fixed.toml"
    path.write_text(text + "\n[fixed]\nvolts = [1.0, 1.0]\n")
    line = _one_line(capsys, ["design", str(path), "--out", str(tmp_path / "out")])
    assert "fixed.volts" in line and "volts" not in line.split("not designed:")[1], line


def test_f15_a_controller_named_after_another_kind_is_refused(tmp_path, capsys):
    # "passive" as the label of an mr_constant row
    path = tmp_path / "ctl.toml"
    path.write_text('name = "passive"\n[controller]\nkind = "mr_constant"\n')
    argv = ["evaluate", "--controllers", str(path), "--ensemble", str(TINY), "--out", str(tmp_path / "out")]
    line = _one_line(capsys, argv)
    assert "name = 'passive'" in line and "mr_constant" in line, line


def test_f15_evaluate_and_design_stopped_say_so():
    from washsim3d.studies.sweep import SweepInterrupted

    err = SweepInterrupted(Path("r.csv"), finished=1, interrupted=1, total=3)
    assert str(err).startswith("sweep interrupted: 1 of 3 runs finished")
    assert err.message("evaluate").startswith("evaluate interrupted: 1 of 3")
    assert err.message("design").startswith("design interrupted: 1 of 3")


# --- F16: rigs ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["rig", "foot", "--force-n", "1e-300"], "--force-n"),  # stiffness 3.9e12 N/m on main
        (["rig", "bumper-static", "--force-n", "0.001"], "--force-n"),
        (["rig", "bumper", "--speed-m-s", "1e-300"], "--speed-m-s"),  # restitution -1 on main
    ],
)
def test_f16_rig_inputs_without_meaning_are_refused(capsys, argv, field):
    line = _one_line(capsys, argv)
    assert field in line and "at least" in line, line


def test_f16_a_damper_loop_far_from_its_law_says_so():
    # a friction of 1e300 N: the "expected" energy was printed with 300 digits beside 317 J
    from washsim3d.studies import rigs

    result = {"kind": "friction", "amplitude_m": 0.01, "freq_hz": 2.0, "volts": 0.0, "timestep_s": 5e-4,
              "energy_j": 253.5, "energy_expected_j": 4e298, "f_max_n": 8068.75, "f_min_n": -8068.75,
              "friction_n": 1e300, "damping_ns_per_m": 277.0}  # fmt: skip
    lines = rigs.table(result)
    assert max(len(line) for line in lines) < 200, lines
    assert any(line.startswith("note:") and "no meaning" in line for line in lines), lines
    sane = dict(result, energy_expected_j=250.0)
    assert not any(line.startswith("note:") for line in rigs.table(sane))
    assert "= 250.0000" in rigs.table(sane)[1]  # ordinary values print as before
