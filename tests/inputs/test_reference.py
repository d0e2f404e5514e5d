"""The file-format reference (docs: File formats, Machine parameters) lists every key of
every schema, with the range its value is checked against."""

from __future__ import annotations

import pytest

from washsim3d.inputs import reference
from washsim3d.inputs.scenario_schema import CONTROLLER_SECTIONS, SECTIONS, ScenarioFile, parameter_meta
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import allowed_text, describe


def _keys(name: str) -> dict[str, set[str]]:
    return {t.name: {k.key for k in t.keys} for t in reference.FORMATS[name]()}


def test_every_scenario_key_and_controller_gain_is_listed():
    tables = _keys("scenario")
    assert tables[""] == set(ScenarioFile.model_fields)
    for section, model in SECTIONS.items():
        assert tables[section] == set(model.model_fields), section
    controllers = _keys("controller")
    for kind, model in CONTROLLER_SECTIONS.items():
        assert controllers[f'controller (kind = "{kind}")'] == set(model.model_fields)


@pytest.mark.parametrize("name", sorted(reference.FORMATS))
def test_every_format_renders_a_row_per_key(name):
    text = reference.format_markdown(name)
    for table in reference.FORMATS[name]():
        for key in table.keys:
            assert f"| `{key.key}` |" in text


def test_a_keys_range_is_the_one_its_value_is_checked_against():
    floor = {k.key: k for k in next(t for t in reference.scenario_tables() if t.name == "floor").keys}
    assert floor["mu"].allowed == allowed_text(parameter_meta("floor.friction"))
    assert floor["mu"].default == "`0.4`" and "floor.friction" in floor["mu"].source
    tumble = {k.key: k for k in reference.program_tables()[1].keys}
    assert tumble["turn_s"].default == "`12`" and tumble["speed_rpm"].unit == "rpm"


def test_every_machine_parameter_path_is_listed():
    text = reference.parameters_markdown()
    for path, *_ in describe(MachineParams()):
        assert f"| {path} |" in text
