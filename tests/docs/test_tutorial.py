"""The tutorial (docs/tutorial.md) works as written: its files load, its command lines
parse, and its Python runs (on its own scenario cut to 0.4 s, so that this stays fast)."""

from __future__ import annotations

import re
import shlex
import tomllib
from pathlib import Path

import pytest
import tomli_w
from conftest import ROOT

from washsim3d.cli_parser import build_parser
from washsim3d.inputs.scenario import load_scenario
from washsim3d.inputs.sweep_file import load_sweep

TUTORIAL = ROOT / "docs" / "tutorial.md"
BLOCK = re.compile(r"(?:<!-- file: (?P<file>\S+) -->\n)?```(?P<lang>\w+)\n(?P<code>.*?)```", re.DOTALL)


def blocks(lang: str) -> list[tuple[str | None, str]]:
    """(file name or None, code) of each ``lang`` code block of the tutorial, in order."""
    return [(m["file"], m["code"]) for m in BLOCK.finditer(TUTORIAL.read_text()) if m["lang"] == lang]


@pytest.fixture
def tutorial_files(tmp_path: Path) -> Path:
    """The tutorial's files written into a directory, as a reader saves them."""
    files = blocks("toml")
    assert {name for name, _ in files} == {"my_machine.toml", "my_sweep.toml"}
    for name, code in files:
        (tmp_path / name).write_text(code)
    return tmp_path


def test_the_tutorials_files_load(tutorial_files: Path):
    scenario = load_scenario(tutorial_files / "my_machine.toml")
    assert scenario.params.cabinet.mass == 20.0
    assert scenario.duration_s == 65.0  # the text says a 65 s program
    sweep = load_sweep(tutorial_files / "my_sweep.toml")
    assert len(sweep.runs) == 6


def test_the_tutorials_command_lines_parse():
    lines = [
        line.split("#", 1)[0].strip()
        for _, code in blocks("bash")
        for line in code.splitlines()
        if line.strip().startswith("washsim3d ")
    ]
    assert len(lines) >= 5
    parser = build_parser()
    for line in lines:
        parser.parse_args(shlex.split(line)[1:])  # exits 2 (SystemExit) on a stale option


def test_the_tutorials_python_runs(tutorial_files: Path, monkeypatch: pytest.MonkeyPatch, capsys):
    path = tutorial_files / "my_machine.toml"
    data = tomllib.loads(path.read_text())
    data["run"] = {"duration_s": 0.4, "baseline": False}  # the same machine, 0.4 s of it
    data["outputs"] = {"recording": False, "trajectory": True}
    path.write_text(tomli_w.dumps(data))
    monkeypatch.chdir(tutorial_files)
    code = blocks("python")
    assert code
    for _, source in code:
        exec(compile(source, str(TUTORIAL), "exec"), {})
    printed = capsys.readouterr().out
    assert "my_machine" in printed and "net walk" in printed
    assert (tutorial_files / "runs" / "my_machine" / "summary.json").is_file()
