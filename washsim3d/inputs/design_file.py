"""The design file's schema (``washsim3d design SPEC``; the file is described in
washsim3d.studies.design): its keys, types and ranges as pydantic models, and its reader.

The schedule's knots and voltages take their ranges from ``mr_scheduled``'s own gains
(:class:`washsim3d.control.controllers.ScheduledMR`, read when a file is validated); a
parameter's box is ``[low, high]`` or ``[low, high, "log"]``. What needs the kind (which
gains it has, which are designed) is checked by :func:`washsim3d.studies.design.load_spec`,
and every box corner as a whole scenario there. Errors are one
:class:`~washsim3d.errors.InputError` naming the file, the key path, the value and what is
allowed.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from washsim3d.control.controllers import ScheduledMR
from washsim3d.files import read_toml
from washsim3d.inputs.scenario_schema import pydantic_error, value_type
from washsim3d.quantities import field_meta

MAX_KNOTS = 20

BOX_TEXT = '[low, high] with low < high, or [low, high, "log"] with 0 < low < high'


def _box(value: Any) -> tuple[float, float, bool]:
    """A parameter's box as (low, high, log)."""
    if not isinstance(value, list) or len(value) not in (2, 3):
        raise ValueError(BOX_TEXT)
    log = len(value) == 3 and value[2] == "log"
    low, high = value[:2]
    numbers = all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in (low, high)
    )
    if (len(value) == 3 and not log) or not numbers or not low < high or (log and low <= 0):
        raise ValueError(BOX_TEXT)
    return float(low), float(high), log


Box = Annotated[tuple[float, float, bool], BeforeValidator(_box)]


def _floats(table: Any) -> Any:
    """TOML integers as floats where floats are meant (a fixed gain of 300 is 300.0 N)."""
    if not isinstance(table, dict):
        return table

    def real(v: Any) -> Any:
        return float(v) if isinstance(v, int) and not isinstance(v, bool) else v

    return {k: [real(i) for i in v] if isinstance(v, list) else real(v) for k, v in table.items()}


def _knot_type(name: str) -> Any:
    """An item of mr_scheduled's table column ``name``: its declared range, read now."""
    return value_type(lambda: {**field_meta(ScheduledMR, name), "items": False})


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, use_attribute_docstrings=True)


class ScheduleSection(_Table):
    speeds_rpm: Annotated[list[_knot_type("speeds_rpm")], Field(min_length=2, max_length=MAX_KNOTS)]
    volts: Annotated[list[_knot_type("volts")], Field(min_length=2, max_length=2)] = [0.0, 2.25]


Weight = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class ObjectiveSection(_Table):
    amplitude_weight: Weight = 10.0
    """per m of p90 tub amplitude above passive's (J = p90 walk + the weighted terms, m)"""
    strike_weight: Weight = 0.002
    """per strike per case above passive's"""
    stopped_weight: Weight = 1.0
    """per stopped (diverged) case, as a fraction of the cases"""


class SpecFile(_Table):
    """The design file's keys and types (strict: unknown keys and wrong types are refused)."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")]
    """the design's name; its directory is ``runs/design_<name>`` by default"""
    description: str = ""
    """what it designs, in a line"""
    ensemble: str
    """the training ensemble file, relative to the design file"""
    cases: Annotated[int, Field(ge=1)] | None = None
    """use the ensemble's first N cases (default: all of them)"""
    kind: str
    """the controller kind whose gains are designed (docs: Controller)"""
    trials: Annotated[int, Field(ge=1, le=10_000)]
    """optuna trials in all (a rerun continues to this many)"""
    sampler: Literal["tpe", "cmaes"] = "tpe"
    """optuna's sampler"""
    seed: Annotated[int, Field(ge=0)] = 0
    """the sampler's seed"""
    batch: Annotated[int, Field(ge=1, le=1000)] = 1
    """trials run together (their cases share the workers)"""
    schedule: ScheduleSection | None = None
    """mr_scheduled only: the table's speeds and its voltage range (each knot's voltage is designed)"""
    parameters: dict[str, Box] = {}
    """gain = [low, high] or [low, high, "log"]: the box each designed gain is searched in"""
    fixed: Annotated[dict[str, Any], BeforeValidator(_floats)] = {}
    """gain = value: gains held, not designed"""
    objective: ObjectiveSection = ObjectiveSection()
    """the weights of the objective J, which the design minimises"""


def _tables(loc: tuple[Any, ...]) -> tuple[str, list[str]] | None:
    if not loc:
        return "the design file's top level", list(SpecFile.model_fields)
    if loc == ("objective",):
        return "[objective]", list(ObjectiveSection.model_fields)
    if loc == ("schedule",):
        return "[schedule]", list(ScheduleSection.model_fields)
    return None


def read_spec_file(path: Path) -> SpecFile:
    """Read a design file and validate its keys, types and ranges."""
    raw = read_toml(path, what="design")
    try:
        return SpecFile.model_validate(raw)
    except ValidationError as err:
        raise pydantic_error(err, str(path), tables=_tables) from None
