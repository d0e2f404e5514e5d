"""The command line: stable JSON keys, thesis defaults, and one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from washsim3d import sdof
from washsim3d.machine.params import SdofParams


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "washsim3d", *args], capture_output=True, text=True, timeout=600, check=False
    )


def test_sdof_json_of_thesis_2002_is_table_2_1():
    out = run_cli("sdof", "--params", "thesis_2002", "--speeds-rpm", "100,180,600", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert [r["speed_rpm"] for r in rows] == [100.0, 180.0, 600.0]
    p = SdofParams()
    for row in rows:
        # f_rsf_dynamic_n: the dynamic sliding criterion (issue 15), beside eq. 2.14
        keys = {"machine", "speed_rpm", "amplitude_m", "phase_rad", "f_ver_n", "f_rsf_n", "f_rsf_dynamic_n"}
        assert set(row) == keys
        assert row["machine"] == "thesis_2002 (SDOF reduction)"
        omega = row["speed_rpm"] * sdof.RPM
        assert row["amplitude_m"] == pytest.approx(sdof.amplitude(omega, p), rel=1e-9)
        assert row["f_rsf_n"] == pytest.approx(sdof.resistive_sliding_force(omega, p), rel=1e-9)
        dynamic = sdof.resistive_sliding_force_dynamic(omega, p)
        assert row["f_rsf_dynamic_n"] == pytest.approx(dynamic, rel=1e-9)
    assert rows[1]["amplitude_m"] == pytest.approx(0.0221, abs=5e-5)  # thesis, 180 rpm


def test_sdof_options_change_the_model():
    out = run_cli(
        "sdof", "--params", "thesis_2002", "--speeds-rpm", "180", "--damping", "1030", "--mu", "0.3", "--json"
    )
    row = json.loads(out.stdout)[0]
    assert row["machine"] == "thesis_2002 (SDOF reduction) with --damping 1030, --mu 0.3"
    p = SdofParams(damping=1030.0, friction=0.3)
    assert row["amplitude_m"] == pytest.approx(sdof.amplitude(180 * sdof.RPM, p), rel=1e-9)
    assert row["f_rsf_n"] == pytest.approx(sdof.resistive_sliding_force(180 * sdof.RPM, p), rel=1e-9)


def test_modes_json_keys():
    out = run_cli("modes", "--params", "thesis_2002", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    # stroke_m: the stroke at which friction elements are linearised (issue 14); state: the
    # dampers' state linearised in (issue 22), every row
    keys = {"machine", "freq_hz", "damping_ratio", "label", "shape", "stroke_m", "state"}
    assert rows and all(set(r) == keys for r in rows)
    assert any(r["label"] == "tub vertical bounce" for r in rows)


def test_validate_sdof_json_keys():
    out = run_cli("validate-sdof", "--speeds-rpm", "180,600", "--configurations", "vertical", "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert len(rows) == 2
    for row in rows:
        assert {"speed_rpm", "sdof_amplitude_m", "mjcf_amplitude_m", "rel_error"} <= set(row)
        assert abs(row["rel_error"]) < 0.01


@pytest.mark.parametrize(
    ("args", "names_in_message"),
    [
        (("sdof", "--mass", "-5"), ("--mass", "-5", "> 0")),
        (("sdof", "--mu", "-0.2"), ("--mu", "-0.2", ">= 0")),
        (("sdof", "--speeds-rpm", "100,fast"), ("--speeds-rpm", "fast", "numbers")),
        (("modes", "--set", "load.unbalnce_mass=1"), ("load.unbalnce_mass", "1", "known parameter")),
        (("modes", "--set", "tub.shell_mass=-3"), ("tub.shell_mass", "-3", "> 0")),
        (("modes", "--params", "nope"), ("params", "nope", "thesis_2002")),
        (("spin", "--speed-rpm", "-10"), ("--speed-rpm", "-10", "> 0")),
        (
            ("validate-sdof", "--configurations", "upside_down"),
            ("--configurations", "upside_down", "vertical"),
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(args, names_in_message):
    out = run_cli(*args)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert "Traceback" not in out.stderr
    for text in names_in_message:
        assert text in lines[0]


def test_spin_reports_amplitude_and_walk():
    out = run_cli("spin", "--speed-rpm", "600", "--settle-s", "1", "--json")
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    assert row["tub_amplitude_z_m"] == pytest.approx(row["sdof_amplitude_m"], rel=0.1)
    assert "cabinet_walk_m" in row and "cabinet_yaw_rad" in row
    # the walk after the settle, the start transient apart (tests/studies/test_spin_settle.py)
    assert {"start_walk_m", "start_yaw_rad"} <= set(row) and row["settle_s"] == 1.0
    assert row["machine"].startswith("thesis_2002_designed (the main job")  # its load and floor


def test_mr_loop_json_and_files(tmp_path):
    out = run_cli("mr-loop", "--volts", "0,2.25", "--out", str(tmp_path / "loops"), "--json")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert [r["volts"] for r in rows] == [0.0, 2.25]
    assert all({"volts", "f_max_n", "f_min_n"} <= set(r) for r in rows)
    assert rows[0]["f_max_n"] == pytest.approx(478.0, rel=0.03)  # REFERENCES.md, Spencer 0 V
    assert (tmp_path / "loops" / "mr_loops.npz").exists()
    again = run_cli("mr-loop", "--volts", "0", "--out", str(tmp_path / "loops"))
    assert again.returncode == 2 and "--force" in again.stderr  # nothing overwritten silently


@pytest.mark.parametrize(
    ("args", "names_in_message"),
    [
        (("mr-loop", "--volts", "3.5"), ("--volts", "3.5", "0 to 2.25 V")),
        (("mr-loop", "--mr-model", "lord"), ("--mr-model", "lord", "spencer_1997")),
        (("estimate-unbalance", "--balanced-kg", "12"), ("--balanced-kg", "12", "0 to 9 kg")),
        (("estimate-unbalance", "--unbalance-kg", "-1"), ("--unbalance-kg", "-1", "0 to 1.6 kg")),
    ],
)
def test_issue_3_commands_refuse_bad_input(args, names_in_message):
    out = run_cli(*args)
    assert out.returncode == 2
    line = out.stderr.strip().splitlines()[-1]
    for text in names_in_message:
        assert text in line


def test_spin_on_the_main_job_walks_under_a_millimetre_once_settled():
    # the main job's machine as it runs (0.2 kg m, mu = 0.3, 0.25 ms): the start's kick moves the
    # cabinet ~1.5 mm, then the spin holds it (the rated 0.7 kg m of the bare parameter set walks)
    from washsim3d.inputs.main_job import MAIN_SCENARIO

    out = run_cli("spin", str(MAIN_SCENARIO), "--speed-rpm", "1000", "--settle-s", "2", "--json")
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    assert row["machine"].startswith("thesis_2002_designed+walk_nominal (from ")
    assert row["cabinet_walk_m"] < 1e-3 < row["start_walk_m"]
