"""The file formats' reference, generated from their schemas: every key of a scenario,
program, sweep, ensemble, design and controller file with its type, unit, allowed range,
default and source, as Markdown tables (the docs site's "File formats" page, written by
``docs/hooks.py`` at build time).

Nothing here restates a range: a key's range is read from the same ``quantity()``
declaration or pydantic constraint its value is checked against (:class:`Declared` markers,
``annotated_types`` constraints), so the page cannot drift from the validation.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Iterator
from typing import Any, Literal

import annotated_types
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from washsim3d.control.registry import KINDS
from washsim3d.inputs.design_file import SpecFile
from washsim3d.inputs.ensemble import EnsembleFile
from washsim3d.inputs.programs import SEGMENTS, ProgramFile, Segment
from washsim3d.inputs.scenario_schema import (
    CONTROLLER_SECTIONS,
    SCENARIO_KEYS,
    Declared,
    ScenarioFile,
    parameter_meta,
)
from washsim3d.inputs.sweep_file import SweepFile
from washsim3d.machine.parameter_sets import PARAMETER_SETS
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import allowed_text, unit_text

COLUMNS = ("key", "type", "unit", "allowed", "default", "source / meaning")


@dataclasses.dataclass(frozen=True)
class Key:
    """One key of a file format, as the reference lists it."""

    key: str
    type: str
    unit: str
    allowed: str
    default: str
    source: str

    def cells(self) -> tuple[str, ...]:
        return (f"`{self.key}`", self.type, self.unit, self.allowed, self.default, self.source)


@dataclasses.dataclass(frozen=True)
class Table:
    """The keys of one TOML table (``""``: the file's top level)."""

    name: str
    keys: tuple[Key, ...]


def _unwrap(annotation: Any) -> tuple[Any, list[Any], bool]:
    """(the bare type, every Annotated metadata item on the way, whether None is allowed)."""
    metadata: list[Any] = []
    optional = False
    while True:
        origin = typing.get_origin(annotation)
        if origin is typing.Annotated:
            metadata.extend(annotation.__metadata__)
            annotation = typing.get_args(annotation)[0]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            optional = optional or len(args) < len(typing.get_args(annotation))
            if len(args) != 1:  # a tagged union of tables (the controller kinds)
                return annotation, metadata, optional
            annotation = args[0]
        else:
            return annotation, metadata, optional


def _constraints(metadata: list[Any]) -> str:
    """A pydantic constraint list as the errors word it."""
    bounds = {"ge": None, "gt": None, "le": None, "lt": None}
    parts = []
    for m in metadata:
        for name in bounds:
            if isinstance(m, getattr(annotated_types, name.title())):
                bounds[name] = getattr(m, name)
        for sub in getattr(m, "metadata", []):  # a Field(ge=...) nested in Annotated
            for name in bounds:
                if isinstance(sub, getattr(annotated_types, name.title())):
                    bounds[name] = getattr(sub, name)
        if getattr(m, "pattern", None):
            parts.append("a name of letters, digits, '_', '.' and '-'")
    if any(v is not None for v in bounds.values()):
        parts.insert(0, allowed_text({**bounds, "unit": ""}, what="number").removeprefix("a finite "))
    return "; ".join(parts)


def _lengths(metadata: list[Any]) -> str:
    low = next((m.min_length for m in metadata if isinstance(m, annotated_types.MinLen)), None)
    for m in metadata:  # Field(min_length=...) inside Annotated
        for sub in getattr(m, "metadata", []):
            if isinstance(sub, annotated_types.MinLen):
                low = sub.min_length
    high = next((m.max_length for m in metadata if isinstance(m, annotated_types.MaxLen)), None)
    for m in metadata:
        for sub in getattr(m, "metadata", []):
            if isinstance(sub, annotated_types.MaxLen):
                high = sub.max_length
    if low is not None and low == high:
        return f"{low} values"
    if low is not None and high is not None:
        return f"{low} to {high} values"
    return f"at least {low} value(s)" if low is not None else ""


def _declared(metadata: list[Any]) -> dict[str, Any] | None:
    found = next((m for m in metadata if isinstance(m, Declared)), None)
    return found.read() if found is not None else None


def describe_type(annotation: Any, metadata: list[Any]) -> tuple[str, str, str, str]:
    """(type, unit, allowed, source) of a field's annotation and metadata."""
    bare, inner, optional = _unwrap(annotation)
    metadata = [*metadata, *inner]
    origin = typing.get_origin(bare)
    if origin in (list, tuple) and typing.get_origin(bare) is not None:
        args = [a for a in typing.get_args(bare) if a is not Ellipsis]
        item = describe_type(args[0], []) if args else ("value", "", "", "")
        meta = _declared(metadata)
        if meta is not None:  # a [low, high] pair checked as a whole
            return "[low, high]", unit_text(meta), _range(meta).replace("a number", "each"), meta["source"]
        count = _lengths(metadata)
        allowed = "; ".join(x for x in (count, f"each {item[2]}" if item[2] else "") if x)
        return f"list of {item[0]}", item[1], allowed, item[3]
    meta = _declared(metadata)
    if meta is not None:
        whole = any(isinstance(m, Declared) and m.whole for m in metadata)
        kind = "string" if meta.get("choices") is not None else "whole number" if whole else "number"
        return kind, unit_text(meta), _range(meta), meta.get("source", "")
    if origin is Literal:
        return "string", "", allowed_text({"choices": typing.get_args(bare)}), ""
    if isinstance(bare, type) and issubclass(bare, BaseModel):
        return "table", "", "see its table below", ""
    if origin is dict or bare is dict:
        return "table", "", "", ""
    if typing.get_origin(bare) in (typing.Union, types.UnionType):
        return "table", "", "", ""
    names = {str: "string", bool: "true or false", int: "whole number", float: "number"}
    return names.get(bare, "value"), "", _constraints(metadata), ""


def _range(meta: dict[str, Any]) -> str:
    bounds = [meta.get(k) for k in ("ge", "gt", "le", "lt")]
    if meta.get("choices") is None and all(b is None for b in bounds):
        return "any finite number"
    text = allowed_text(meta)
    if meta.get("floor") is not None:
        text += f" (practical: >= {meta['floor']:g})"
    return text


def _default(field: Any) -> str:
    if field.is_required():
        return "required"
    value = field.default
    if field.default_factory is not None:
        value = field.default_factory()
    if value is PydanticUndefined or value is None:
        return "unset"
    if isinstance(value, BaseModel):
        return "(its table)"
    return f"`{_toml(value)}`"


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}" if not value else "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def model_keys(
    model: type[BaseModel], notes: dict[str, str] | None = None, *, unset: str = "unset"
) -> tuple[Key, ...]:
    """Every field of ``model`` as a :class:`Key` (``notes``: a meaning by key, beside the
    source; ``unset``: what a key left out means, e.g. "the parameter set's")."""
    keys = []
    for name, field in model.model_fields.items():
        kind, unit, allowed, source = describe_type(field.annotation, list(field.metadata))
        meaning = "; ".join(x for x in (field.description or "", (notes or {}).get(name, ""), source) if x)
        default = _default(field)
        keys.append(Key(name, kind, unit, allowed, unset if default == "unset" else default, meaning))
    return tuple(keys)


def _sub_tables(model: type[BaseModel], prefix: str = "") -> Iterator[tuple[str, type[BaseModel]]]:
    for name, field in model.model_fields.items():
        bare, _, _ = _unwrap(field.annotation)
        if isinstance(bare, type) and issubclass(bare, BaseModel):
            yield f"{prefix}{name}", bare


def _scenario_notes() -> dict[str, dict[str, str]]:
    """Per table, the scenario keys that set a machine parameter: that parameter's path."""
    notes: dict[str, dict[str, str]] = {}
    for path, key in SCENARIO_KEYS.items():
        table, name = key.split(".")
        notes.setdefault(table, {})[name] = f"sets machine parameter `{path}`"
    return notes


def _dataclass_default(cls: type, name: str) -> str:
    """The default of dataclass field ``name``, as the reference shows it."""
    f = cls.__dataclass_fields__[name]  # type: ignore[attr-defined]
    if f.default is not dataclasses.MISSING:
        return f"`{_toml(f.default)}`" if f.default is not None else "unset"
    if f.default_factory is not dataclasses.MISSING:
        return f"`{_toml(f.default_factory())}`"
    return "required"


def scenario_tables() -> list[Table]:
    notes = _scenario_notes()
    tables = [Table("", model_keys(ScenarioFile))]
    sets = allowed_text({"choices": tuple(PARAMETER_SETS)})  # the names parameter_set() takes
    for name, model in _sub_tables(ScenarioFile):
        unset = "the parameter set's" if name in notes else "unset"
        keys = model_keys(model, notes.get(name), unset=unset)
        if name == "machine":
            keys = tuple(dataclasses.replace(k, allowed=sets) if k.key == "params" else k for k in keys)
        tables.append(Table(name, keys))
    return tables


def program_tables() -> list[Table]:
    tables = [Table("", model_keys(ProgramFile))]
    for kind, model in SEGMENTS.items():
        keys = [
            dataclasses.replace(k, default=_dataclass_default(Segment, k.key)) if k.default == "unset" else k
            for k in model_keys(model)
        ]
        tables.append(Table(f'segment (kind = "{kind}")', tuple(keys)))
    return tables


def controller_tables() -> list[Table]:
    tables = []
    for name, kind in KINDS.items():
        keys = [  # a gain left out keeps its class's default
            dataclasses.replace(k, default=_dataclass_default(kind.cls, k.key))
            if k.default == "unset" and k.key in kind.gains
            else k
            for k in model_keys(CONTROLLER_SECTIONS[name])
        ]
        tables.append(Table(f'controller (kind = "{name}")', tuple(keys)))
    return tables


def _tables_of(model: type[BaseModel]) -> list[Table]:
    return [Table("", model_keys(model))] + [Table(n, model_keys(m)) for n, m in _sub_tables(model)]


FORMATS = {
    "scenario": scenario_tables,
    "program": program_tables,
    "sweep": lambda: _tables_of(SweepFile),
    "ensemble": lambda: _tables_of(EnsembleFile),
    "design": lambda: _tables_of(SpecFile),
    "controller": controller_tables,
}
"""Each file format's tables, by the name the docs use."""


def parameter_rows() -> list[tuple[str, str, str, str, str]]:
    """(path, default of MachineParams(), unit, allowed, source): every machine parameter a
    scenario's ``[machine] set`` table or ``--set`` may change."""
    rows = []
    for path, value, unit, source in _describe(MachineParams()):
        meta = parameter_meta(path)
        rows.append((path, _toml(value), unit if unit not in ("", "1") else "", _range_of(meta), source))
    return rows


def _describe(params: Any, prefix: str = "") -> list[tuple[str, Any, str, str]]:
    from washsim3d.quantities import describe

    return describe(params, prefix)


def _range_of(meta: dict[str, Any]) -> str:
    if meta.get("length") is not None or meta.get("items"):
        each = allowed_text({**meta, "length": None, "items": False})
        count = " or ".join(map(str, meta["length"])) + " values" if meta.get("length") else "a list"
        return f"{count}, each {each.removeprefix('a finite number ').removeprefix('a number ')}"
    return _range(meta)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown_table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return lines


def format_markdown(name: str) -> str:
    """The reference of file format ``name`` (a key of :data:`FORMATS`) as Markdown."""
    lines: list[str] = []
    for table in FORMATS[name]():
        title = "the top level" if not table.name else f"`[{table.name}]`"
        lines += [f"**{title}**", ""]
        lines += markdown_table(COLUMNS, [k.cells() for k in table.keys])
        lines.append("")
    return "\n".join(lines)


def parameters_markdown() -> str:
    """Every machine parameter path (defaults of ``MachineParams()``) as a Markdown table,
    with the parameter sets that exist."""
    lines = [
        "Parameter sets (`[machine] params`, `--params`): " + ", ".join(f"`{n}`" for n in PARAMETER_SETS),
        "",
    ]
    lines += markdown_table(("path", "default", "unit", "allowed", "source"), parameter_rows())
    return "\n".join(lines) + "\n"
