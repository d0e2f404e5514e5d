"""The command line's conventions, walked over the parser: every command and option explained,
closed sets as choices, one default machine named in the output, --version, view's one line
without a display."""

from __future__ import annotations

import argparse
import json

import pytest

from washsim3d import cli
from washsim3d.cli_parser import GROUPS, build_parser, machine
from washsim3d.inputs.main_job import MAIN_SCENARIO, main_machine


def _commands(parser: argparse.ArgumentParser, prefix: str = "") -> dict[str, argparse.ArgumentParser]:
    """Every (sub)command's parser by its full name, rig's rigs included."""
    found = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found[f"{prefix}{name}"] = sub
                found.update(_commands(sub, f"{prefix}{name} "))
    return found


COMMANDS = _commands(build_parser())


def test_the_walk_finds_every_command_and_rig():
    assert {
        "run",
        "params",
        "view",
        "rig",
        "rig damper",
        "rig foot",
        "rig bumper",
        "rig bumper-static",
    } <= set(COMMANDS)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_has_a_description_and_every_option_a_help(name):
    parser = COMMANDS[name]
    assert parser.description and len(parser.description) > 40, name
    assert "`" not in parser.description and ":func:" not in parser.description, parser.description
    for action in parser._actions:
        if action.help == argparse.SUPPRESS or isinstance(action, argparse._SubParsersAction):
            continue
        assert action.help, (name, action.option_strings or action.dest)
        assert "`" not in action.help and ":func:" not in action.help, (name, action.help)
    parser.format_help()  # every %(default)s / %(choices)s in the help formats


def test_every_command_is_in_one_group_of_the_top_help():
    top = {name for name in COMMANDS if " " not in name}
    grouped = [name for names in GROUPS.values() for name in names]
    assert sorted(grouped) == sorted(top)
    text = build_parser().format_help()
    for group in GROUPS:
        assert f"{group}:" in text
    assert "`" not in text


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith("washsim3d 0.")


def test_the_default_machine_is_the_main_jobs():
    assert f'params = "{main_machine()}"' in MAIN_SCENARIO.read_text()
    commands = (
        "spin",
        "modes",
        "sdof",
        "params",
        "rig foot",
        "rig damper",
        "estimate-unbalance",
        "compare-controllers",
    )
    for name in commands:
        assert machine(build_parser().parse_args(name.split())).name == main_machine(), name


def test_a_name_outside_a_closed_set_is_one_line_with_a_suggestion(capsys):
    assert cli.main(["rig", "damper", "--damper", "fricton"]) == cli.EXIT_INPUT
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--damper = 'fricton'" in line and "did you mean 'friction'" in line
    assert cli.main(["rn"]) == cli.EXIT_INPUT
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "'rn'" in line and "did you mean 'run'" in line


def test_each_rig_takes_only_its_own_options(capsys):
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["rig", "foot", "--damper", "mr"])
    assert exit_.value.code == cli.EXIT_INPUT
    assert "unrecognized arguments: --damper" in capsys.readouterr().err


def test_params_lists_every_path_with_unit_range_and_source(capsys):
    assert cli.main(["params", "--set", "floor.friction=0.3", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    by_path = {r["path"]: r for r in rows}
    assert all(r["machine"] == f"{main_machine()} with floor.friction=0.3" for r in rows)
    assert by_path["floor.friction"]["value"] == 0.3 and by_path["floor.friction"]["source"] == "--set"
    assert by_path["floor.friction"]["allowed"] == "a number from 0 to 5"
    assert by_path["tub.radius"]["source"].startswith(f"parameter set {main_machine()}")
    assert by_path["cabinet.mass"]["unit"] == "kg" and "eq. 2.11" in by_path["cabinet.mass"]["source"]
    # every path params lists is one --set takes
    from washsim3d.machine.parameter_sets import parameter_set
    from washsim3d.quantities import override

    p = override(parameter_set(main_machine()), {"floor.friction": 0.3})
    for r in rows:
        if isinstance(r["value"], float):
            assert override(p, {r["path"]: r["value"]}) == p, r["path"]


def test_view_without_a_display_is_one_line_naming_the_headless_ways(tmp_path, monkeypatch, capsys):
    (tmp_path / "recording.rrd").write_bytes(b"")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert cli.main(["view", str(tmp_path), "--json"]) == cli.EXIT_NO_VIEWER != 0
    out, err = capsys.readouterr()
    (line,) = err.strip().splitlines()
    assert out == "" and "display" in line and "rerun" in line and "--out" in line
