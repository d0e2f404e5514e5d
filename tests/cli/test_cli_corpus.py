"""A held-out corpus of broken inputs for every command's flags and files (issue 12, item 4).

Every case: exit code 2, stderr exactly one line that names the flag or key that is wrong
and the value, never a traceback or a crash log, and an existing run directory left
byte-for-byte as it was. Most cases run in-process (``cli.main`` with ``capsys``); a few
as subprocesses, to show that no traceback reaches a real terminal. No case starts a long
simulation: each is refused before one would start.
"""

from __future__ import annotations

import os
import string
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import BROKEN
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from washsim3d import cli

VALID = BROKEN / "valid" / "short.toml"
PROGRAM = BROKEN / "programs" / "ok.toml"
HUGE, TINY = "1e300", "1e-300"


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    """Default paths (runs/, figures/, crash logs) land in the test's directory."""
    monkeypatch.chdir(tmp_path)


def _refused(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run ``washsim3d argv`` in-process; the one line it printed (exit 2 asserted)."""
    try:
        code = cli.main(argv)
    except SystemExit as exit_:  # argparse's own refusals
        code = exit_.code
    out, err = capsys.readouterr()
    assert code == cli.EXIT_INPUT, (argv, code, err)
    assert out == "" and "Traceback" not in err and "crash-" not in err, (argv, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, (argv, err)
    return lines[0]


# --- every numeric flag: huge, tiny, negative, zero, NaN, inf, empty, wrong type, unicode -----

BAD_NUMBERS = ["nan", "inf", "-inf", "", "abc", "1,2,x", "１２", "-1e300", " "]
"""Refused by every number option, whatever its range."""

SDOF_VISCOUS = ["sdof", "--params", "thesis_2002", "--speeds-rpm", "100"]
"""sdof on the viscous machine, whose closed forms overflow at absurd values (the friction
machines' describing function answers them)."""

NUMBER_FLAGS = [  # (command and the options that keep a valid run short, the flag, its out-of-range values)
    (SDOF_VISCOUS, "--mass", ["-1", "0", HUGE]),
    (SDOF_VISCOUS, "--stiffness", ["-1", "0", TINY]),
    (SDOF_VISCOUS, "--damping", ["-1", HUGE]),
    (SDOF_VISCOUS, "--unbalance", ["-1"]),
    (SDOF_VISCOUS, "--mu", ["-1"]),
    (SDOF_VISCOUS, "--machine-mass", ["-1", "0"]),
    (["modes"], "--max-freq-hz", ["-1", "0"]),
    (["spin"], "--speed-rpm", ["-1", "0", HUGE, TINY]),
    (["spin"], "--settle-s", ["-1", HUGE]),
    (["mr-loop", "--out", "{tmp}/mr"], "--freq-hz", ["-1", "0", HUGE, TINY]),
    (["mr-loop", "--out", "{tmp}/mr"], "--amplitude-m", ["-1", "0", HUGE]),
    (["estimate-unbalance"], "--balanced-kg", ["-1", HUGE]),
    (["estimate-unbalance"], "--unbalance-kg", ["-1", HUGE]),
    (["estimate-unbalance"], "--workers", ["-1", "0"]),
    (["compare-controllers"], "--mr-constant-volts", ["-1", HUGE]),
    (["bench"], "--repeats", ["-1", "0"]),
    (["sweep", "{tmp}/missing.toml"], "--workers", ["-1", "0"]),
]
WHOLE_FLAGS = {"--workers", "--repeats"}

LIST_FLAGS = [  # comma-separated numbers
    (["sdof"], "--speeds-rpm", ["-1", HUGE, "100,,200", "100,nan", "100;200", "100,１２"]),
    (["validate-sdof"], "--speeds-rpm", ["0", HUGE, TINY, "180,-5", "1e9"]),
    (["mr-loop", "--out", "{tmp}/mr"], "--volts", ["-1", HUGE, "0,,1", "0,2.5"]),
    (["step-study", "--scenario", str(VALID)], "--steps-ms", ["0", HUGE, TINY, "1,x"]),
]


def _number_cases() -> list[tuple[list[str], str, str]]:
    cases = []
    for base, flag, values in NUMBER_FLAGS:
        extra = ["1.5", TINY] if flag in WHOLE_FLAGS else []  # a count is a whole number
        for value in BAD_NUMBERS + values + extra:
            cases.append((base, flag, value))
    for base, flag, values in LIST_FLAGS:
        for value in ["", "abc", "nan", "inf", "１２", *values]:
            cases.append((base, flag, value))
    return cases


NUMBER_CASES = _number_cases()


def _names_value(value: str, line: str) -> bool:
    """The line shows the value (or, for a list, its bad item), as typed or as a number."""
    for text in (value, *value.split(","), *value.split(";")):
        shown = [repr(text), text.strip() and f"= {text.strip()}"]
        try:
            shown += [f"= {float(text)!r}", f"= {float(text):g}"]
        except ValueError:
            pass
        if any(s and s in line for s in shown):
            return True
    return False


@pytest.mark.parametrize(
    ("base", "flag", "value"), NUMBER_CASES, ids=[f"{b[0]} {f}={v!r}" for b, f, v in NUMBER_CASES]
)
def test_a_bad_number_is_refused_naming_the_flag_and_value(capsys, tmp_path, base, flag, value):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in base] + [flag, value]
    line = _refused(capsys, argv)
    assert flag in line, line
    assert _names_value(value, line), line
    assert not (tmp_path / "mr").exists()  # nothing written


# --- --params and --set --------------------------------------------------------------------

MACHINE_COMMANDS = ["modes", "spin", "validate-sdof", "estimate-unbalance", "compare-controllers"]
SET_CASES = [  # (the --set item(s), fragments the line must hold)
    (["load.unbalance_mass"], ["--set", "'load.unbalance_mass'", "PATH=VALUE"]),
    (["=1"], ["--set", "'=1'", "PATH=VALUE"]),
    (["  =1"], ["--set", "PATH=VALUE"]),
    (["load.unbalance_mass="], ["load.unbalance_mass", "''", ">= 0"]),
    (["load.unbalance_mass=abc"], ["load.unbalance_mass", "'abc'"]),
    (["load.unbalance_mass=nan"], ["load.unbalance_mass", "nan"]),
    (["load.unbalance_mass=-inf"], ["load.unbalance_mass", "-inf"]),
    (["load.unbalance_mass=１２"], ["load.unbalance_mass", "'１２'", "a finite number"]),
    (["load.unbalance_mass=1e300"], ["load.unbalance_mass", "1e+300"]),
    (["drum.mass=1e300"], ["drum.mass", "1e+300"]),
    (["μ=0.3"], ["μ", "known parameter"]),
    (["floor.μ=0.3"], ["floor.μ", "friction"]),
    (["floor.friction=0.3=4"], ["floor.friction", "'0.3=4'"]),
    (["load=1"], ["load", "leaf parameter"]),
    (["load.unbalance_mass.x=1"], ["load.unbalance_mass.x"]),
    (["load..unbalance_mass=1"], ["load..unbalance_mass"]),
    (["name=x"], ["name", "known parameter"]),
    (["floor.friction_per_foot=0.3,0.3,0.3,0.3"], ["floor.friction_per_foot", "4 numbers"]),
    (["load.unbalance_position=top"], ["load.unbalance_position", "'top'", "'front'"]),
    (["floor.friction=true"], ["floor.friction", "'true'"]),
    (["physics.noslip_iterations=2.5"], ["physics.noslip_iterations", "2.5", "whole number"]),
    (["physics.noslip_iterations=100000000000000000000"], ["physics.noslip_iterations", "from 0 to 1000"]),
    (["physics.timestep=1e-300"], ["physics.timestep", "1e-300", ">= 1e-06 s"]),
    (["physics.timestep=0"], ["physics.timestep", "> 0"]),
    (["floor.friction=0.3", "floor.friction=0.4"], ["--set", "floor.friction", "twice"]),
]


# estimate-unbalance sets the loads itself (--balanced-kg, --unbalance-kg): no load --set there
SET_RUNS = [
    pytest.param(command, items, fragments, id=f"{command}-{items!r}")
    for command in MACHINE_COMMANDS
    for items, fragments in SET_CASES
    if not (command == "estimate-unbalance" and items[0].startswith(("load.", "drum.mass")))
]


@pytest.mark.parametrize(("command", "items", "fragments"), SET_RUNS)
def test_a_bad_set_is_refused_naming_the_parameter(capsys, command, items, fragments):
    argv = [command] + [a for item in items for a in ("--set", item)]
    line = _refused(capsys, argv)
    for fragment in fragments:
        assert fragment in line, (fragment, line)


@pytest.mark.parametrize("command", MACHINE_COMMANDS)
@pytest.mark.parametrize("name", ["", "nope", "THESIS_2002", "thesis_2002 ", "ｔｈｅｓｉｓ_2002"])
def test_an_unknown_parameter_set_is_refused_naming_params(capsys, command, name):
    line = _refused(capsys, [command, "--params", name])
    assert f"--params = {name!r}" in line and "thesis_2002" in line


# --- name lists ------------------------------------------------------------------------------

NAME_CASES = [
    (["validate-sdof"], "--configurations", ["", "x", "vertical,", "Vertical", "ｖｅｒｔｉｃａｌ"]),
    (["compare-controllers"], "--controllers", ["", "x", "passive,", "ｐａｓｓｉｖｅ"]),
    (["compare-controllers"], "--models", ["", "3d,", "2d", "3D"]),
    (["mr-loop", "--out", "{tmp}/mr"], "--mr-model", ["", "nope", "washer_mr ", "ｓｐｅｎｃｅｒ_1997"]),
]


@pytest.mark.parametrize(
    ("base", "flag", "value"),
    [(b, f, v) for b, f, vs in NAME_CASES for v in vs],
    ids=[f"{b[0]} {f}={v!r}" for b, f, vs in NAME_CASES for v in vs],
)
def test_a_bad_name_is_refused_naming_the_flag(capsys, tmp_path, base, flag, value):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in base] + [flag, value]
    line = _refused(capsys, argv)
    assert flag in line and "expected" in line, line


# --- paths: missing, a directory for a file, a file for a directory, empty, unwritable ----------


def _paths(tmp: Path) -> dict[str, Path]:
    (tmp / "a_file").write_text("not a washsim3d file\n")
    (tmp / "a_dir").mkdir()
    return {"file": tmp / "a_file", "dir": tmp / "a_dir", "missing": tmp / "missing.toml"}


PATH_CASES = [  # (argv with {file} {dir} {missing} {valid}, fragments)
    (["run", "{dir}"], ["scenario", "directory"]),
    (["run", ""], ["scenario", "directory"]),
    (["run", "{missing}"], ["scenario", "missing.toml", "existing TOML file"]),
    (["run", "{file}"], ["scenario", "a_file", "valid TOML"]),
    (["run", "{valid}", "--out", ""], ["--out", "''", "not empty"]),
    (["run", "{valid}", "--out", "{file}"], ["--out", "a_file", "file"]),
    (["run", "{valid}", "--out", "{file}/sub"], ["--out", "a_file", "is a file"]),
    (["run", "{valid}", "--out", "/proc/washsim3d"], ["--out", "/proc/washsim3d"]),
    (["sweep", "{dir}"], ["sweep", "directory"]),
    (["sweep", ""], ["sweep", "directory"]),
    (["sweep", "{missing}"], ["sweep", "missing.toml"]),
    (["sweep", "{file}"], ["sweep", "a_file"]),
    (["step-study", "--scenario", "{dir}"], ["scenario", "directory"]),
    (["step-study", "--scenario", ""], ["scenario", "directory"]),
    (["compare-controllers", "--scenario", "{dir}"], ["scenario", "directory"]),
    (["compare-controllers", "--scenario", ""], ["scenario", "directory"]),
    (["compare-controllers", "--scenario", "{missing}"], ["scenario", "missing.toml"]),
    (["mr-loop", "--out", ""], ["--out", "not empty"]),
    (["mr-loop", "--out", "{file}"], ["--out", "a_file", "file"]),
    (["figures", "--out", ""], ["--out", "not empty"]),
    (["figures", "--out", "{file}"], ["--out", "a_file"]),
    (["figures", "--out", "{tmp}/figs", "--mr-loops", "{dir}"], ["--mr-loops", "a_dir", "directory"]),
    (["figures", "--out", "{tmp}/figs", "--validation", "{dir}"], ["--validation", "a_dir", "directory"]),
    (["figures", "--out", "{tmp}/figs", "--run", "{file}"], ["--run", "a_file", "file"]),
    (["figures", "--out", "{tmp}/figs", "--run", ""], ["--run", "not empty"]),
    (["estimate-unbalance", "--table", "{dir}"], ["--table", "a_dir", "directory"]),
    (["estimate-unbalance", "--table", "{file}"], ["--table", "a_file", "look-up table"]),
    (["estimate-unbalance", "--table", "{file}/x.json"], ["--table", "a_file"]),
    (["estimate-unbalance", "--table", ""], ["--table", "not empty"]),
    (["view", ""], ["RUN_DIR", "recording.rrd"]),
    (["view", "{file}"], ["RUN_DIR", "a_file"]),
    (["view", "{missing}"], ["RUN_DIR", "missing.toml"]),
]


@pytest.mark.parametrize(("argv", "fragments"), PATH_CASES, ids=[" ".join(a) for a, _ in PATH_CASES])
def test_a_bad_path_is_refused_naming_the_flag(capsys, tmp_path, argv, fragments):
    paths = _paths(tmp_path)
    fill = {**{k: str(v) for k, v in paths.items()}, "valid": str(VALID), "tmp": str(tmp_path)}
    line = _refused(capsys, [a.format(**fill) for a in argv])
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    assert paths["file"].read_text() == "not a washsim3d file\n"
    assert not list(paths["dir"].iterdir())


def test_figures_refuse_loops_and_validation_files_that_are_not_theirs(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    junk = tmp_path / "junk"
    junk.write_bytes(b"\x00\x01 not npz, not json")
    for flag in ("--mr-loops", "--validation"):
        line = _refused(capsys, ["figures", "--out", str(tmp_path / "figs"), flag, str(junk)])
        assert flag in line and str(junk) in line, line


# --- generated: any text that is not a plain finite number, for every number option ----------

NOT_A_NUMBER = st.one_of(
    st.text(string.ascii_letters + ",;:_ ", max_size=6),
    st.text(alphabet=st.characters(min_codepoint=0xFF10, max_codepoint=0xFF19), min_size=1, max_size=4),
    st.sampled_from(["nan", "-nan", "inf", "+inf", "-Infinity", "1e400", "-1e400", "0x10", "1e"]),
).filter(lambda t: not t.strip().lstrip("-+").replace(".", "", 1).isdigit())


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_generated_non_numbers_are_refused_by_every_number_option(capsys, data):
    base, flag, _ = data.draw(st.sampled_from([c for c in NUMBER_FLAGS if "{tmp}" not in " ".join(c[0])]))
    value = data.draw(NOT_A_NUMBER, label="value")
    line = _refused(capsys, [*base, flag, value])
    assert flag in line and repr(value) in line, line


# --- a real terminal: no traceback, one line (subprocesses, in parallel) ---------------------------


def test_a_user_sees_one_line_and_the_run_directory_is_kept(tmp_path):
    run = tmp_path / "finished"
    run.mkdir()
    before = {"summary.json": b'{"status": "ok"}', "scenario.toml": b'name = "kept"\n'}
    for name, content in before.items():
        (run / name).write_bytes(content)
    (tmp_path / "dir.toml").mkdir()
    cases = [
        (["run", str(tmp_path / "dir.toml"), "--out", str(run), "--force"], "scenario"),
        (["sweep", str(tmp_path), "--out", str(run)], "sweep"),
        (["modes", "--set", "load.unbalance_mass=1e300"], "load.unbalance_mass"),  # MuJoCo warns here
        (["sdof", "--mass", "-inf"], "--mass"),
        (["spin", "--speed-rpm", "1e300"], "--speed-rpm"),
    ]
    env = {**os.environ, "PYTHONWARNINGS": "default"}  # warnings shown: none may reach the line
    washsim3d = [sys.executable, "-m", "washsim3d"]
    procs = [
        subprocess.Popen(
            [*washsim3d, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
        )
        for argv, _ in cases
    ]
    for (argv, field), proc in zip(cases, procs, strict=True):
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, (argv, err)
        assert out == "" and "Traceback" not in err, (argv, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and field in lines[0], (argv, err)
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before
