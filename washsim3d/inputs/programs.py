"""Wash programs as data: segments of drum speed over time (thesis Fig. 2.5, section 3.4).

A program file (TOML) is a list of ``[[segment]]`` tables:

- ``kind = "tumble"``: reversing wash at ``speed_rpm`` (52), ``turn_s`` in each direction
  with ``pause_s`` at rest between turns;
- ``kind = "hold"``: constant ``speed_rpm`` (e.g. the 100 rpm distribution plateau, a spin);
- ``kind = "ramp"``: linear from the previous segment's end speed to ``to_rpm``;
- ``kind = "coast"``: motor off, the drum runs down on its bearing damping.

Every segment has ``duration_s``. Each number's unit and range is declared once, on
:class:`Segment`'s fields; the file's pydantic schema (one model per kind) reads them when a
file is validated. Errors name the file, the key path, the value and what is allowed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numba.extending
import numpy as np
from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, ValidationError, create_model

from washsim3d.errors import InputError
from washsim3d.files import read_toml
from washsim3d.inputs.scenario_schema import value_type
from washsim3d.machine.drive import MAX_SPEED_RPM
from washsim3d.quantities import field_meta, quantity

KINDS = ("tumble", "hold", "ramp", "coast")

_KEYS = {
    "tumble": {"kind", "duration_s", "speed_rpm", "turn_s", "pause_s"},
    "hold": {"kind", "duration_s", "speed_rpm"},
    "ramp": {"kind", "duration_s", "to_rpm"},
    "coast": {"kind", "duration_s"},
}


_RATED = "the machine's rated maximum (washsim3d.machine.drive.MAX_SPEED_RPM)"


@dataclass(frozen=True, kw_only=True)
class Segment:
    """One segment. The fields' ranges are what a program file may hold (the schema reads
    them); a segment built in code (a supervisor's rewrite) is not checked again."""

    kind: str = quantity(unit="", source="thesis Fig. 2.5, section 3.4", choices=KINDS)
    duration_s: float = quantity(unit="s", source="a segment lasts", gt=0.0)
    speed_rpm: float = quantity(0.0, unit="rpm", source=_RATED, ge=0.0, le=MAX_SPEED_RPM)
    to_rpm: float = quantity(0.0, unit="rpm", source=_RATED, ge=0.0, le=MAX_SPEED_RPM)
    turn_s: float = quantity(12.0, unit="s", source="thesis section 3.4 (a tumble must turn)", gt=0.0)
    pause_s: float = quantity(3.0, unit="s", source="thesis section 3.4", ge=0.0)


@dataclass(frozen=True)
class Program:
    """A sequence of segments; :meth:`reference` gives the speed command at a time."""

    name: str
    segments: tuple[Segment, ...]

    @property
    def duration_s(self) -> float:
        return sum(s.duration_s for s in self.segments)

    def _starts(self) -> list[tuple[float, float, Segment]]:
        """(start time, speed at start, segment) for each segment."""
        out, t, speed = [], 0.0, 0.0
        for seg in self.segments:
            out.append((t, speed, seg))
            t += seg.duration_s
            speed = _end_speed(seg, speed)
        return out

    @functools.cached_property
    def table(self) -> np.ndarray:
        """The segments as rows (start s, kind code, duration s, speed rpm, to rpm, turn s,
        pause s, speed at start rpm): what :func:`reference_from_table` reads."""
        return np.array(
            [
                (start, KINDS.index(s.kind), s.duration_s, s.speed_rpm, s.to_rpm, s.turn_s, s.pause_s, v0)
                for start, v0, s in self._starts()
            ],
            dtype=float,
        ).reshape(-1, 8)

    def reference(self, time_s: float) -> float | None:
        """Drum speed command (rpm, signed) at ``time_s``; None while coasting or after the end."""
        value = reference_from_table(self.table, time_s)
        return None if math.isnan(value) else value


def program_from_table(name: str, table: np.ndarray) -> Program:
    """The program whose :attr:`Program.table` is ``table`` (e.g. one a supervisor rewrote
    during a run: washsim3d.sim.supervisor)."""
    return Program(
        name=name,
        segments=tuple(
            Segment(
                kind=KINDS[int(row[1])],
                duration_s=float(row[2]),
                speed_rpm=float(row[3]),
                to_rpm=float(row[4]),
                turn_s=float(row[5]),
                pause_s=float(row[6]),
            )
            for row in np.asarray(table, float).reshape(-1, 8)
        ),
    )


def _end_speed(seg: Segment, speed0: float) -> float:
    return {"tumble": 0.0, "hold": seg.speed_rpm, "ramp": seg.to_rpm, "coast": 0.0}[seg.kind]


@numba.extending.register_jitable
def reference_from_table(table, time_s):  # noqa: ANN001, ANN201
    """The speed command (rpm; NaN while coasting or after the end) of a program table.

    Plain Python for :meth:`Program.reference`, and compiled into the control callback.
    """
    for i in range(table.shape[0]):
        start, kind, duration = table[i, 0], table[i, 1], table[i, 2]
        if time_s < start + duration:
            speed, to, turn, pause, speed0 = table[i, 3], table[i, 4], table[i, 5], table[i, 6], table[i, 7]
            t = time_s - start
            if kind == _HOLD:
                return speed
            if kind == _RAMP:
                return speed0 + (to - speed0) * t / duration
            if kind == _TUMBLE:
                phase = t % (2.0 * (turn + pause))  # t >= 0: equals fmod
                if phase < turn:
                    return speed
                if turn + pause <= phase < 2 * turn + pause:
                    return -speed
                return 0.0
            return math.nan  # coast
    return math.nan


_TUMBLE, _HOLD, _RAMP = KINDS.index("tumble"), KINDS.index("hold"), KINDS.index("ramp")


# --- the program file's schema --------------------------------------------------------------

_REQUIRED = ("duration_s", "speed_rpm", "to_rpm")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, use_attribute_docstrings=True)


def _segment_model(kind: str) -> type[BaseModel]:
    """A ``kind`` segment's table: its keys (sorted: the first bad one is reported), each
    number's range read from :class:`Segment`'s field when a file is validated."""
    fields: dict[str, Any] = {"kind": (Literal[kind], ...)}  # type: ignore[valid-type]
    for key in sorted(_KEYS[kind] - {"kind"}):
        value = value_type(lambda key=key: field_meta(Segment, key))
        fields[key] = (value, ...) if key in _REQUIRED else (value | None, None)
    return create_model(f"{kind.title()}Segment", __base__=_Strict, **fields)


SEGMENTS = {kind: _segment_model(kind) for kind in KINDS}


def _segment_kind(value: Any) -> str | None:
    kind = value.get("kind") if isinstance(value, dict) else None
    return kind if isinstance(kind, str) and kind in KINDS else None


class ProgramFile(_Strict):
    name: Any = None
    """the program's name (default: the file's)"""
    description: Any = None
    """what the program is, in a line"""
    segment: Annotated[
        list[
            Annotated[
                Union[tuple(Annotated[m, Tag(k)] for k, m in SEGMENTS.items())],  # noqa: UP007
                Discriminator(_segment_kind),
            ]
        ],
        Field(min_length=1),
    ]


def _program_error(err: ValidationError, data: dict[str, Any], where: str) -> InputError:
    """The error a user meets first, in the file's order: the segment list, unknown top-level
    keys (alphabetical), then each segment's table, kind, unknown keys and values."""

    def rank(e: Any) -> tuple:
        loc = tuple(e["loc"])
        if loc[0] != "segment":
            return (1, str(loc[0]))
        if len(loc) == 1:
            return (0,)
        extra = e["type"] == "extra_forbidden"
        return (2, loc[1], len(loc) > 2, extra is False, str(loc[-1]))

    first = min(err.errors(), key=rank)
    loc, value, kind = tuple(first["loc"]), first.get("input"), first["type"]
    if loc == ("segment",):
        return InputError(
            "segment", data.get("segment"), "a non-empty list of [[segment]] tables", where=where
        )
    if loc[0] != "segment":
        return InputError(
            loc[0], value, "only name, description and [[segment]] at the top level", where=where
        )
    path = f"segment[{loc[1]}]"
    raw = data["segment"][loc[1]]
    if len(loc) == 2:  # no table of a known kind
        if not isinstance(raw, dict):
            return InputError(path, raw, "a table", where=where)
        return InputError(f"{path}.kind", raw.get("kind"), "one of " + ", ".join(KINDS), where=where)
    key = loc[-1]
    if kind == "extra_forbidden":
        allowed = f"keys of a {loc[2]} segment: " + ", ".join(sorted(_KEYS[loc[2]]))
        return InputError(f"{path}.{key}", value, allowed, where=where)
    if kind == "missing":
        return InputError(f"{path}.{key}", None, "a number (required)", where=where)
    return InputError(f"{path}.{key}", value, first["msg"].removeprefix("Value error, "), where=where)


def program_from_dict(data: dict[str, Any], *, where: str = "program") -> Program:
    """Validate a parsed program table; errors name ``where`` and the key path."""
    try:
        parsed = ProgramFile.model_validate(data)
    except ValidationError as err:
        raise _program_error(err, data if isinstance(data, dict) else {}, where) from None
    segments = tuple(Segment(**seg.model_dump(exclude_none=True)) for seg in parsed.segment)
    name = data.get("name", where)
    return Program(name=str(name), segments=segments)


def load_program(path: str | Path) -> Program:
    """Read and validate a program file."""
    return program_from_dict(read_toml(path, what="program"), where=str(path))


# package data: washsim3d/experiments links to the top-level experiments/ (pyproject.toml)
EXPERIMENT_DIR = (Path(__file__).resolve().parents[1] / "experiments").resolve()
PROGRAM_DIR = EXPERIMENT_DIR / "programs"
DEFAULT_PROGRAM = PROGRAM_DIR / "default_1000.toml"
