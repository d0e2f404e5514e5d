"""The README is a front page, not a notebook: short, its first lines the two commands for
a fresh machine, its scenario valid, every command of the parser in its command list."""

from __future__ import annotations

import re

from conftest import ROOT

from washsim3d.cli_parser import build_parser
from washsim3d.inputs.scenario import scenario_from_dict

README = (ROOT / "README.md").read_text()


def test_the_readme_is_short_and_starts_with_the_two_commands():
    assert len(README.splitlines()) <= 150
    first = README.splitlines()[:4]
    assert first[0] == "```bash" and first[3] == "```"
    assert first[1].endswith(".venv/bin/washsim3d run experiments/walk_nominal.toml --force")
    assert first[2].endswith('pip install -q -e ".[dev]" && .venv/bin/pytest')
    assert (ROOT / "experiments" / "walk_nominal.toml").is_file()


def test_the_readmes_scenario_is_valid():
    import tomllib

    (block,) = re.findall(r"```toml\n(.*?)```", README, re.DOTALL)
    scenario = scenario_from_dict(tomllib.loads(block), where="README.md", base_dir=ROOT)
    assert scenario.params.cabinet.mass == 20.0


def test_every_command_is_in_the_readmes_command_list():
    parser = build_parser()
    (commands,) = (a for a in parser._actions if a.dest == "command")
    listed = README[README.index("## Commands") : README.index("## Python")]
    missing = [name for name in commands.choices if f"`{name}" not in listed]
    assert not missing, f"README.md's command list lacks {missing}"


def test_the_readme_links_only_to_files_in_the_repository():
    for target in re.findall(r"\]\(([^)#]+)\)", README):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), target
    assert "DESIGN.md" not in README and "REFERENCES.md" not in README


def test_the_readmes_result_tables_are_the_ones_the_pages_give():
    """The standard: tables in the docs are generated from run outputs, never retyped. The
    README's controller and supervisor tables must be docs/results/readme_table.py's output
    from the pages `washsim3d report` wrote (regenerate.sh writes them in)."""
    import importlib.util

    path = ROOT / "docs" / "results" / "readme_table.py"
    spec = importlib.util.spec_from_file_location("readme_table", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for header, make in module.GENERATED:
        assert module.readme_table(README, header) == make(), "run docs/results/readme_table.py --write"
