"""One name for one quantity (issue 25): a scenario key may also be written as its machine
parameter's path where that lies in the same table (``[floor] friction`` for ``mu``); the
scenario's own names stay, and are what a run directory's scenario.toml writes."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
import tomli_w

from washsim3d.errors import InputError
from washsim3d.inputs.scenario import ALIASES, load_scenario
from washsim3d.inputs.sweep_file import load_sweep

VALUES = {  # a value each alias may take, unlike its default
    "load.balanced_mass": 2.0,
    "load.unbalance_mass": 1.0,
    "load.unbalance_radius": 0.18,
    "load.laundry_dry_mass": 3.0,
    "floor.friction": 0.3,
    "floor.friction_per_foot": [0.3, 0.35, 0.4, 0.45],
    "physics.timestep": 0.00025,
}


def _write(path: Path, short: Path, table: dict) -> Path:
    data = tomllib.loads(short.read_text())
    for key, value in table.items():
        section, _, name = key.partition(".")
        data.setdefault(section, {})[name] = value
    path.write_text(tomli_w.dumps(data))
    return path


def test_every_alias_is_a_scenario_key_in_the_same_table():
    assert set(ALIASES) == set(VALUES)
    for alias, key in ALIASES.items():
        assert alias.split(".")[0] == key.split(".")[0] and alias != key


@pytest.mark.parametrize("alias", sorted(VALUES))
def test_an_alias_sets_what_its_scenario_key_sets(alias, short_scenario, tmp_path):
    value = VALUES[alias]
    by_alias = load_scenario(_write(tmp_path / "a.toml", short_scenario, {alias: value}))
    by_key = load_scenario(_write(tmp_path / "k.toml", short_scenario, {ALIASES[alias]: value}))
    assert by_alias.params == by_key.params
    assert by_alias.as_run() == by_key.as_run()  # scenario.toml keeps the scenario's names


def test_an_alias_is_named_in_its_error_and_not_taken_beside_its_key(short_scenario, tmp_path):
    with pytest.raises(InputError) as err:
        load_scenario(_write(tmp_path / "bad.toml", short_scenario, {"floor.friction": 9.0}))
    assert err.value.field == "floor.friction" and "from 0 to 5" in err.value.allowed
    with pytest.raises(InputError) as err:
        load_scenario(
            _write(tmp_path / "bad.toml", short_scenario, {"floor.friction_per_foot": [0.3] * 3 + [-1.0]})
        )
    assert err.value.field == "floor.friction_per_foot[3]"
    both = {"floor.friction": 0.3, "floor.mu": 0.4}
    with pytest.raises(InputError) as err:
        load_scenario(_write(tmp_path / "both.toml", short_scenario, both))
    assert err.value.field == "floor.friction" and "not both" in err.value.allowed


def test_a_sweep_axis_and_with_changes_take_an_alias(short_scenario, tmp_path):
    base = load_scenario(short_scenario)
    assert base.with_changes({"floor.friction": 0.3}).params.floor.friction == 0.3
    with pytest.raises(InputError) as err:
        base.with_changes({"physics.timestep": 0.01})  # a walk's steps end at 5 ms
    assert err.value.field == "physics.timestep"
    with pytest.raises(InputError, match="not both"):
        base.with_changes({"floor.friction": 0.3, "floor.mu": 0.3})
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(tomli_w.dumps({"scenario": str(short_scenario), "grid": {"floor.friction": [0.3, 9.0]}}))
    with pytest.raises(InputError) as err:
        load_sweep(sweep)
    assert err.value.field == 'grid."floor.friction"' and err.value.value == 9.0
