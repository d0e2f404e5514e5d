"""Wash programs as data: segments of drum speed over time (thesis Fig. 2.5, section 3.4).

A program file (TOML) is a list of ``[[segment]]`` tables:

- ``kind = "tumble"``: reversing wash at ``speed_rpm`` (52), ``turn_s`` in each direction
  with ``pause_s`` at rest between turns;
- ``kind = "hold"``: constant ``speed_rpm`` (e.g. the 100 rpm distribution plateau, a spin);
- ``kind = "ramp"``: linear from the previous segment's end speed to ``to_rpm``;
- ``kind = "coast"``: motor off, the drum runs down on its bearing damping.

Every segment has ``duration_s``. Errors name the file, the key path and what is allowed.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba.extending
import numpy as np

from washsim3d.errors import InputError
from washsim3d.files import read_toml
from washsim3d.machine.drive import MAX_SPEED_RPM

KINDS = ("tumble", "hold", "ramp", "coast")

_KEYS = {
    "tumble": {"kind", "duration_s", "speed_rpm", "turn_s", "pause_s"},
    "hold": {"kind", "duration_s", "speed_rpm"},
    "ramp": {"kind", "duration_s", "to_rpm"},
    "coast": {"kind", "duration_s"},
}


@dataclass(frozen=True, kw_only=True)
class Segment:
    kind: str
    duration_s: float
    speed_rpm: float = 0.0
    to_rpm: float = 0.0
    turn_s: float = 12.0
    pause_s: float = 3.0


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


def program_from_dict(data: dict[str, Any], *, where: str = "program") -> Program:
    """Validate a parsed program table; errors name ``where`` and the key path."""
    segments_raw = data.get("segment")
    if not isinstance(segments_raw, list) or not segments_raw:
        raise InputError("segment", segments_raw, "a non-empty list of [[segment]] tables", where=where)
    unknown = set(data) - {"name", "segment", "description"}
    if unknown:
        key = sorted(unknown)[0]
        raise InputError(
            key, data[key], "only name, description and [[segment]] at the top level", where=where
        )
    segments = []
    for i, raw in enumerate(segments_raw):
        path = f"segment[{i}]"
        if not isinstance(raw, dict):
            raise InputError(path, raw, "a table", where=where)
        kind = raw.get("kind")
        if kind not in KINDS:
            raise InputError(f"{path}.kind", kind, "one of " + ", ".join(KINDS), where=where)
        extra = set(raw) - _KEYS[kind]
        if extra:
            key = sorted(extra)[0]
            raise InputError(
                f"{path}.{key}",
                raw[key],
                f"keys of a {kind} segment: " + ", ".join(sorted(_KEYS[kind])),
                where=where,
            )
        for key in sorted(_KEYS[kind] - {"kind"}):
            if key not in raw and key in ("duration_s", "speed_rpm", "to_rpm"):
                raise InputError(f"{path}.{key}", None, "a number (required)", where=where)
            if key not in raw:
                continue
            value = raw[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"{path}.{key}", value, "a finite number", where=where)
            low = 1e-9 if key in ("duration_s", "turn_s") else 0.0  # a tumble must turn
            if key in ("speed_rpm", "to_rpm"):
                if not 0.0 <= value <= MAX_SPEED_RPM:
                    raise InputError(
                        f"{path}.{key}",
                        value,
                        f"0 to {MAX_SPEED_RPM:g} rpm (the machine's rated maximum)",
                        where=where,
                    )
            elif value < low:
                allowed = {"duration_s": "a duration > 0 s", "turn_s": "a time > 0 s"}.get(
                    key, "a time >= 0 s"
                )
                raise InputError(f"{path}.{key}", value, allowed, where=where)
        segments.append(Segment(**{k: float(v) if k != "kind" else v for k, v in raw.items()}))
    name = data.get("name", where)
    return Program(name=str(name), segments=tuple(segments))


def load_program(path: str | Path) -> Program:
    """Read and validate a program file."""
    return program_from_dict(read_toml(path, what="program"), where=str(path))


# package data: washsim3d/experiments links to the top-level experiments/ (pyproject.toml)
EXPERIMENT_DIR = (Path(__file__).resolve().parents[1] / "experiments").resolve()
PROGRAM_DIR = EXPERIMENT_DIR / "programs"
DEFAULT_PROGRAM = PROGRAM_DIR / "default_1000.toml"
