"""The value type of every settable number: a dataclass field with its unit, source and range.

:func:`quantity` declares a field (unit, source, allowed range or choices, practical floor);
:class:`Checked` validates every such field when its dataclass is created;
:func:`override` replaces dotted-path fields of a tree of such dataclasses, checking each
value against its field; :func:`describe` and :func:`to_dict` list a tree. The machine's
parameters (:mod:`washsim3d.machine.params`), the drive and the dampers are built from it;
the scenario schema reads the same metadata, so a range is declared once.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field
from typing import Any

from washsim3d.errors import InputError


def quantity(
    default: Any,
    *,
    unit: str,
    source: str,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[str, ...] | None = None,
    length: tuple[int, ...] | None = None,
    floor: float | None = None,
) -> Any:
    """A dataclass field that carries its unit, its source and its allowed range.

    ``length``: the field is a tuple of numbers with one of these lengths, each in range.
    ``floor``: the smallest value that is practical (within the range; e.g. a time step
    below it would take days to simulate), refused with its own message.
    """
    meta = {
        "unit": unit,
        "source": source,
        "ge": ge,
        "gt": gt,
        "le": le,
        "lt": lt,
        "choices": choices,
        "length": length,
        "floor": floor,
    }
    return field(default=default, metadata=meta)


def _allowed_text(meta: dict[str, Any]) -> str:
    if meta["choices"] is not None:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    parts = []
    if meta["gt"] is not None:
        parts.append(f"> {meta['gt']:g}")
    if meta["ge"] is not None:
        parts.append(f">= {meta['ge']:g}")
    if meta["lt"] is not None:
        parts.append(f"< {meta['lt']:g}")
    if meta["le"] is not None:
        parts.append(f"<= {meta['le']:g}")
    unit = f" {meta['unit']}" if meta["unit"] not in ("", "1") else ""
    return ("a finite number " + " and ".join(parts) + unit).strip()


def check_value(name: str, value: Any, meta: dict[str, Any]) -> None:
    """Raise :class:`InputError` unless ``value`` satisfies the field metadata ``meta``."""
    if meta.get("length") is not None:
        lengths = meta["length"]
        if not isinstance(value, (tuple, list)) or len(value) not in lengths:
            raise InputError(
                name,
                value,
                "a list of "
                + " or ".join(str(n) for n in lengths)
                + " numbers, "
                + _allowed_text(meta).removeprefix("a finite number ")
                + " each",
            )
        for item in value:
            check_value(name, item, {**meta, "length": None})
        return
    if meta["choices"] is not None:
        if value not in meta["choices"]:
            raise InputError(name, value, _allowed_text(meta))
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(name, value, _allowed_text(meta))
    bad = (
        (meta["gt"] is not None and not value > meta["gt"])
        or (meta["ge"] is not None and not value >= meta["ge"])
        or (meta["lt"] is not None and not value < meta["lt"])
        or (meta["le"] is not None and not value <= meta["le"])
    )
    if bad:
        raise InputError(name, value, _allowed_text(meta))
    if meta.get("floor") is not None and value < meta["floor"]:
        unit = f" {meta['unit']}" if meta["unit"] not in ("", "1") else ""
        raise InputError(
            name, value, f">= {meta['floor']:g}{unit} (a smaller value takes too long to simulate)"
        )


class Checked:
    """Validates every field against its metadata when the dataclass is created."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if "unit" in f.metadata:
                check_value(f.name, getattr(self, f.name), dict(f.metadata))


def override(params: Any, changes: dict[str, Any]) -> Any:
    """A copy of ``params`` with dotted-path fields replaced, e.g. ``{"load.unbalance_mass": 1}``.

    Unknown paths and values outside a field's range raise :class:`InputError` naming the
    full path.
    """
    for path, value in changes.items():
        params = _replace_path(params, path.split("."), value, path)
    return params


def _replace_path(obj: Any, parts: list[str], value: Any, path: str) -> Any:
    names = {f.name: f for f in dataclasses.fields(obj)}
    head = parts[0]
    if head not in names or head == "name":
        allowed = ", ".join(n for n in names if n != "name")
        raise InputError(path, value, f"a known parameter (here: {allowed})")
    current = getattr(obj, head)
    if len(parts) == 1:
        if dataclasses.is_dataclass(current):
            raise InputError(
                path, value, "a leaf parameter, e.g. " + f"{path}.{dataclasses.fields(current)[0].name}"
            )
        meta = dict(names[head].metadata)
        if isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if isinstance(current, int) and not isinstance(current, bool):  # a count: MuJoCo takes an int
            if isinstance(value, bool) or not isinstance(value, int):
                raise InputError(
                    path, value, "a whole number, " + _allowed_text(meta).removeprefix("a finite number ")
                )
        if isinstance(current, tuple) and isinstance(value, list):
            value = tuple(float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in value)
        try:
            check_value(head, value, meta)
        except InputError as err:
            raise InputError(path, value, err.allowed) from None
        return dataclasses.replace(obj, **{head: value})
    if not dataclasses.is_dataclass(current):
        raise InputError(path, value, f"a known parameter ({'.'.join(parts[:1])} has no fields)")
    return dataclasses.replace(obj, **{head: _replace_path(current, parts[1:], value, path)})


def describe(params: Any, prefix: str = "") -> list[tuple[str, Any, str, str]]:
    """Flat (path, value, unit, source) rows of a parameter tree, for docs and summaries."""
    rows = []
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        path = prefix + f.name
        if dataclasses.is_dataclass(value):
            rows.extend(describe(value, path + "."))
        elif "unit" in f.metadata:
            rows.append((path, value, f.metadata["unit"], f.metadata["source"]))
    return rows


def to_dict(params: Any) -> dict[str, Any]:
    """Nested plain dict of a parameter tree (JSON/TOML friendly)."""
    return dataclasses.asdict(params)
