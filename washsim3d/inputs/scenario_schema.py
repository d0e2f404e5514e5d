"""The scenario file's schema: value types, the pydantic sections, and its error messages.

Every key, type and range of a scenario (washsim3d.inputs.scenario) is declared here: the keys
that set machine parameters take their range from washsim3d.machine.params' metadata, the
controller tables are generated from washsim3d.control.registry. :func:`pydantic_error`
turns the first validation error into one :class:`~washsim3d.errors.InputError`.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    create_model,
    field_validator,
)

from washsim3d.control.registry import KINDS, Kind
from washsim3d.errors import InputError
from washsim3d.machine.drive import MAX_SPEED_RPM
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import allowed_text, check_value, field_meta, quantity

# --- value types ------------------------------------------------------------------------------
# Every range here is read from a quantity() declaration when a value is validated (never
# copied when the schema is built): the machine's parameters (washsim3d.machine.params), the
# controllers' gains (washsim3d.control) and the scenario's own numbers (ScenarioValues).


@dataclass(frozen=True, kw_only=True)
class ScenarioValues:
    """The scenario's own settable numbers (neither machine parameters nor gains), declared
    once; never built, only read (:func:`own_type`)."""

    spin_rpm: float | None = quantity(
        None,
        unit="rpm",
        source="the rated maximum (washsim3d.machine.drive)",
        gt=0.0,
        le=MAX_SPEED_RPM,
    )
    ctrl_dt_s: float | None = quantity(None, unit="s", source="a control period up to 0.1 s", gt=0.0, le=0.1)
    duration_s: float | None = quantity(None, unit="s", source="default: the program's length", gt=0.0)
    sample_dt_s: float = quantity(0.01, unit="s", source="the trajectory's sample period", gt=0.0, le=1.0)


@dataclass(frozen=True)
class Declared:
    """The marker a :func:`value_type` carries in its ``Annotated`` metadata: where its
    quantity() metadata comes from, so that the file-format reference
    (washsim3d.inputs.reference) reads the very range a value is checked against."""

    meta: Callable[[], dict[str, Any]]
    le: float | None = None
    exclude: tuple[str, ...] = ()
    whole: bool = False

    def read(self) -> dict[str, Any]:
        """The metadata now, with ``le`` narrowing the upper bound and ``exclude`` dropping choices."""
        m = dict(self.meta())
        if m.get("choices") is not None:
            m["choices"] = tuple(c for c in m["choices"] if c not in self.exclude)
        elif self.le is not None:
            m["le"] = self.le if m.get("le") is None else min(m["le"], self.le)
        return m


def value_type(
    meta: Callable[[], dict[str, Any]],
    *,
    le: float | None = None,
    exclude: tuple[str, ...] = (),
    whole: bool = False,
) -> Any:
    """A field whose type and range are ``meta()``'s, a quantity's metadata read each time a
    value is validated: a float (TOML integers accepted), a whole number (``whole``: a count)
    or one of its choices, the range in every error. ``le`` narrows the upper bound,
    ``exclude`` drops choices."""
    declared = Declared(meta, le, exclude, whole)

    def check(value: Any) -> Any:
        m = declared.read()
        if m.get("choices") is not None:
            if isinstance(value, str) and value in m["choices"]:
                return value
            raise ValueError(allowed_text(m))
        if whole and (isinstance(value, bool) or not isinstance(value, int)):
            raise ValueError(allowed_text(m, what="whole number"))
        try:  # the floor is the machine's own rule, checked where the parameter is set
            check_value("", value, {**m, "floor": None, "items": False, "length": None})
        except InputError as err:
            raise ValueError(allowed_text(m, what="whole number") if whole else err.allowed) from None
        return int(value) if whole else float(value)

    return Annotated[Any, BeforeValidator(check), declared]


@functools.cache
def _parameter_field(path: str) -> tuple[type, str]:
    """(dataclass, field name) of machine parameter ``path`` (the tree's shape, not a range)."""
    obj: Any = MachineParams()
    *parents, name = path.split(".")
    for part in parents:
        obj = getattr(obj, part)
    if name not in {f.name for f in dataclasses.fields(obj)}:
        raise KeyError(path)
    return type(obj), name


def parameter_meta(path: str) -> dict[str, Any]:
    """The quantity() metadata of machine parameter ``path`` (e.g. ``floor.friction``), read now."""
    return field_meta(*_parameter_field(path))


def parameter_type(path: str, *, le: float | None = None, exclude: tuple[str, ...] = ()) -> Any:
    """The value type of a scenario key that sets machine parameter ``path`` (its range or
    choices from washsim3d.machine.params' ``quantity`` metadata, the one source): ``le`` narrows
    the upper bound, ``exclude`` drops choices (for a list parameter: the type of an item)."""
    cls, name = _parameter_field(path)  # a misspelt path fails at import, not at the first file
    default = cls.__dataclass_fields__[name].default  # type: ignore[attr-defined]
    whole = isinstance(default, int) and not isinstance(default, bool)  # a count
    return value_type(lambda: {**parameter_meta(path), "length": None}, le=le, exclude=exclude, whole=whole)


def own_type(name: str) -> Any:
    """The value type of the scenario's own number ``name`` (:class:`ScenarioValues`)."""
    return value_type(lambda: field_meta(ScenarioValues, name))


ControlPeriod = own_type("ctrl_dt_s")
FourValues = Field(min_length=4, max_length=4)


def flatten_tables(value: Any) -> Any:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``: a table of dotted keys may be written quoted
    (``"suspension.damper_kind" = "mr"``) or as TOML dotted keys / nested tables."""
    if not isinstance(value, dict):
        return value
    flat: dict[str, Any] = {}

    def walk(prefix: str, node: dict[str, Any]) -> None:
        for key, item in node.items():
            if isinstance(item, dict) and item:
                walk(f"{prefix}{key}.", item)
            else:
                flat[f"{prefix}{key}"] = item

    walk("", value)
    return flat


class _Section(BaseModel):
    # a field's docstring is its description (the docs' file-format reference shows it)
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, use_attribute_docstrings=True)


class MachineSection(_Section):
    params: str = "thesis_2002"
    """the named parameter set the machine starts from"""
    set: dict[str, Any] = {}
    """machine parameters changed, by path: ``"cabinet.mass" = 20.0`` (docs: Machine parameters)"""

    @field_validator("set", mode="before")
    @classmethod
    def _flatten(cls, value: Any) -> Any:
        return flatten_tables(value)


class LoadSection(_Section):
    balanced_kg: parameter_type("load.balanced_mass") | None = None
    unbalance_kg: parameter_type("load.unbalance_mass") | None = None
    unbalance_radius_m: parameter_type("load.unbalance_radius") | None = None
    unbalance_position: parameter_type("load.unbalance_position") | None = None
    model: parameter_type("load.model") | None = None
    """the load: ``"point"`` (a balanced shell and a point unbalance) or ``"laundry"`` (lumps in a
    drum with lifters, whose unbalance is measured; docs: The laundry load)"""
    laundry_dry_kg: parameter_type("load.laundry_dry_mass") | None = None
    """a laundry load's dry mass"""
    water_content: parameter_type("load.water_content") | None = None
    """a laundry load's water, kg per kg of dry cloth"""
    lump_count: parameter_type("load.lump_count") | None = None
    """how many lumps a laundry load is"""
    lump_seed: parameter_type("load.lump_seed") | None = None
    """the seed of the lumps' starting heap"""


class FloorSection(_Section):
    mu: parameter_type("floor.friction") = 0.4
    foot_mu: Annotated[list[parameter_type("floor.friction_per_foot")], FourValues] | None = None
    """a friction per foot instead of ``mu`` (front left, front right, rear left, rear right)"""
    foot_height_offsets_m: (
        Annotated[list[parameter_type("cabinet.foot_height_offsets")], FourValues] | None
    ) = None
    """each foot's height above the floor (a rocking machine; order as ``foot_mu``)"""


class ProgramSection(_Section):
    file: str | None = None
    """a program file, relative to the scenario (else the shipped ``programs/<name>.toml``)"""
    name: str | None = None
    """the program's name, where its segments are written inline"""
    segment: list[Any] | None = None
    """the segments inline, instead of ``file`` (each a table as a program file's ``[[segment]]``)"""
    spin_rpm: own_type("spin_rpm") | None = None
    """replaces the speed of the program's fastest hold (its spin) and of the ramp into it"""


# --- the controller: one table per kind, generated from washsim3d.control.registry -----------


class _Controller(_Section):
    def gains(self) -> dict[str, Any]:
        """The kind's gains given in the file (the rest keep washsim3d.control.controllers' defaults)."""
        return self.model_dump(exclude_none=True, exclude={"kind", "ctrl_dt_s"})


def _gain_type(kind: Kind, gain: str, items: bool) -> Any:
    """A gain's type, its range read from the class's field when a value is validated."""
    value = value_type(lambda: {**field_meta(kind.cls, gain), "items": False})
    return Annotated[list[value], Field(min_length=1)] if items else value


def controller_section(kind: Kind) -> type[_Controller]:
    """The pydantic model of a ``[controller]`` table of ``kind``: ``kind``, its gains (None:
    the class's default, unless the kind fills it in), then ``ctrl_dt_s`` where it takes one."""
    fields: dict[str, Any] = {"kind": (Literal[kind.name], kind.name)}  # type: ignore[valid-type]
    for gain, meta in kind.gains.items():
        value = _gain_type(kind, gain, bool(meta["items"]))
        filled = gain in kind.filled
        fields[gain] = (value, getattr(kind.cls, gain)) if filled else (value | None, None)
    if kind.ctrl_dt:
        fields["ctrl_dt_s"] = (ControlPeriod | None, None)
    name = "".join(part.title() for part in kind.name.split("_")) + "Controller"
    return create_model(name, __base__=_Controller, **fields)


CONTROLLER_SECTIONS: dict[str, type[_Controller]] = {name: controller_section(k) for name, k in KINDS.items()}
"""The ``[controller]`` table of each kind of washsim3d.control.registry.KINDS (a test keeps
each kind's gains in step with its class)."""


def _controller_kind(value: Any) -> str | None:
    kind = value.get("kind", "passive") if isinstance(value, dict) else getattr(value, "kind", None)
    return kind if isinstance(kind, str) else None


ControllerSection = Annotated[
    Union[tuple(Annotated[cls, Tag(kind)] for kind, cls in CONTROLLER_SECTIONS.items())],  # noqa: UP007
    Discriminator(_controller_kind),
]


WALK_TIMESTEP_S = 0.000125
"""s: the default step of a walk experiment, chosen by ``washsim3d step-study``
(docs/topics/physics-step.md): the coarsest whose tub amplitude and walk path are within 1 % of a 4x
finer step, for either foot kind. The machine's own default (0.5 ms, washsim3d.machine.params)
converges the tub amplitude (0.03 %) but not the walk (soft-contact sliding converges at
first order). On rubber feet (thesis_2002_friction) walk converges at 0.25 ms, which the
main job and its sweeps set (experiments/walk_nominal.toml)."""


WALK_MAX_TIMESTEP_S = 0.005
"""s: the longest step of a walk experiment (the machine's own range allows more)."""


class PhysicsSection(_Section):
    # a walk experiment narrows the machine's ranges: steps up to 5 ms, and no RK4 (whose
    # dry-friction dampers MuJoCo does not integrate implicitly)
    timestep_s: parameter_type("physics.timestep", le=WALK_MAX_TIMESTEP_S) = WALK_TIMESTEP_S
    integrator: parameter_type("physics.integrator", exclude=("RK4",)) = "implicitfast"


class RunSection(_Section):
    duration_s: own_type("duration_s") | None = None
    """how long to run (shorter than the program: its start only)"""
    sample_dt_s: own_type("sample_dt_s") = ScenarioValues.sample_dt_s
    baseline: bool = True
    """also run the program without the unbalance (``baseline_walk_m``, baseline_trajectory.npz)"""


class OutputsSection(_Section):
    trajectory: bool = True
    """write trajectory.npz (the signals; summary.json is always written)"""
    recording: bool = True
    """write recording.rrd (the Rerun recording, ``washsim3d view``)"""


class ScenarioFile(_Section):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")]
    """the scenario's name; its run directory is ``runs/<name>`` by default"""
    description: str = ""
    """what it runs, in a line (shown on its report)"""
    reproduces: str = ""
    """what it reproduces: a thesis section, a figure, a paper"""
    machine: MachineSection = MachineSection()
    """the machine: a named parameter set and the changes to it"""
    load: LoadSection = LoadSection()
    """the laundry and its unbalance"""
    floor: FloorSection = FloorSection()
    """the floor's friction and level"""
    program: ProgramSection
    """the drum's speed program: a file or segments inline"""
    controller: ControllerSection = CONTROLLER_SECTIONS["passive"]()
    """the suspension's controller; its keys by ``kind`` (see Controller below)"""
    physics: PhysicsSection = PhysicsSection()
    """the physics step and integrator"""
    run: RunSection = RunSection()
    """how long, how finely sampled, with or without a baseline"""
    outputs: OutputsSection = OutputsSection()
    """which files the run directory gets beside summary.json"""


SECTIONS: dict[str, type[_Section]] = {
    "machine": MachineSection,
    "load": LoadSection,
    "floor": FloorSection,
    "program": ProgramSection,
    "physics": PhysicsSection,
    "run": RunSection,
    "outputs": OutputsSection,
}

SCENARIO_KEYS = {
    "load.balanced_mass": "load.balanced_kg",
    "load.unbalance_mass": "load.unbalance_kg",
    "load.unbalance_radius": "load.unbalance_radius_m",
    "load.unbalance_position": "load.unbalance_position",
    "load.model": "load.model",
    "load.laundry_dry_mass": "load.laundry_dry_kg",
    "load.water_content": "load.water_content",
    "load.lump_count": "load.lump_count",
    "load.lump_seed": "load.lump_seed",
    "floor.friction": "floor.mu",
    "floor.friction_per_foot": "floor.foot_mu",
    "cabinet.foot_height_offsets": "floor.foot_height_offsets_m",
    "physics.timestep": "physics.timestep_s",
    "physics.integrator": "physics.integrator",
}
"""Machine parameters (washsim3d.machine.params paths) a scenario sets with its own keys."""

ALIASES = {
    path: key
    for path, key in SCENARIO_KEYS.items()
    if path != key and path.split(".")[0] == key.split(".")[0]
}
"""A scenario key may also be written as its machine parameter's path where that lies in the
same table (``[floor] friction`` for ``mu``, ``[physics] timestep`` for ``timestep_s``...):
one name for one quantity. The scenario's own names stay (experiments/ use them) and are what
a run directory's scenario.toml writes."""


def canonical_key(key: str) -> str:
    """The scenario key of ``key`` (an alias's, else ``key`` itself)."""
    return ALIASES.get(key, key)


def scenario_keys() -> list[str]:
    """Every ``section.key`` of a scenario that a sweep may set (``machine.set.<parameter>``
    besides); the program's segments are not among them (``program.spin_rpm`` is)."""
    keys = ["machine.params"]
    for section, cls in SECTIONS.items():
        if section in ("machine", "program"):
            continue
        keys += [f"{section}.{k}" for k in cls.model_fields]
    keys.append("program.spin_rpm")
    kinds = {k for cls in CONTROLLER_SECTIONS.values() for k in cls.model_fields}
    keys += [f"controller.{k}" for k in ["kind", *sorted(kinds - {"kind"})]]
    return keys


# --- error messages ---------------------------------------------------------------------------


def _keys_of(loc: tuple[Any, ...]) -> tuple[str, list[str]] | None:
    """(what, allowed keys) of the table at ``loc`` (for a misspelt key)."""
    if not loc:
        return "the scenario's top level", list(ScenarioFile.model_fields)
    if len(loc) == 1 and loc[0] in SECTIONS:
        return f"[{loc[0]}]", list(SECTIONS[loc[0]].model_fields)
    if len(loc) == 2 and loc[0] == "controller" and loc[1] in CONTROLLER_SECTIONS:
        return f"a {loc[1]} controller", list(CONTROLLER_SECTIONS[loc[1]].model_fields)
    return None


def key_path(loc: tuple[Any, ...]) -> str:
    """``("floor", "foot_mu", 2)`` -> ``floor.foot_mu[2]`` (a controller kind's tag dropped)."""
    out = ""
    for index, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif index == 1 and loc[0] == "controller" and part in CONTROLLER_SECTIONS:
            continue
        else:
            out += ("." if out else "") + str(part)
    return out


_TYPE_TEXT = {
    "string_type": "a string (in quotes)",
    "bool_type": "true or false",
    "list_type": "a list [...]",
    "dict_type": "a table",
    "model_type": "a table",
    "model_attributes_type": "a table",
    "literal_error": None,
    "string_pattern_mismatch": "a name of letters, digits, '_', '.' and '-' (it names the run directory)",
}


def pydantic_error(
    err: ValidationError,
    where: str,
    *,
    tables: Callable[[tuple[Any, ...]], tuple[str, list[str]] | None] | None = None,
) -> InputError:
    """The first error of a validation as an :class:`InputError` (key path, value, allowed).

    ``tables(loc)`` gives (what, keys) of the table at ``loc`` for a misspelt key (default:
    the scenario's tables)."""
    first = err.errors()[0]
    kind, loc, value = first["type"], tuple(first["loc"]), first.get("input")
    field = key_path(loc)
    message = first["msg"].removeprefix("Value error, ")
    if kind == "extra_forbidden":
        table = (tables or _keys_of)(loc[:-1])
        if table is not None:
            what, keys = table
            message = f"a key of {what}: " + ", ".join(keys)
            close = difflib.get_close_matches(str(loc[-1]), keys, n=1)
            if close:
                message += f" (did you mean {close[0]!r}?)"
        else:
            message = "no such key (check the spelling)"
    elif kind == "missing":
        message, value = "a value (the key is required)", None
    elif kind in ("union_tag_invalid", "union_tag_not_found"):
        kinds = ", ".join(CONTROLLER_SECTIONS)
        if isinstance(value, dict):
            field, value, message = f"{field}.kind", value.get("kind"), f"one of {kinds}"
        else:
            message = f"a table with kind = one of {kinds}"
    elif kind in ("too_short", "too_long"):
        ctx = first.get("ctx", {})
        size = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        message = f"a list of {'at least' if kind == 'too_short' else 'at most'} {size} value(s)"
        if loc[-1] in ("foot_mu", "foot_height_offsets_m"):
            message = "a list of 4 values, one per foot (order washsim3d.machine.names.FEET)"
    elif kind == "literal_error":
        message = "one of " + first["msg"].removeprefix("Input should be ")
    elif _TYPE_TEXT.get(kind):
        message = _TYPE_TEXT[kind]
    else:
        message = message[:1].lower() + message[1:]
    if isinstance(value, dict) and kind not in ("extra_forbidden",):
        value = "{...}"
    return InputError(field or "(top level)", value, message, where=where)
