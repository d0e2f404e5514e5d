"""Ensemble files (TOML): N seeded cases of one scenario, spread over loads, floors and machines.

```toml
name = "training"
description = "..."
scenario = "../walk_nominal.toml"              # the machine, physics and controller base (relative)
program = "../programs/ensemble_spin.toml"     # optional: replaces the scenario's program
seed = 16001                                   # numpy.random.default_rng([seed, case index])
cases = 24
[draw]                                         # uniform over [low, high]
unbalance_kg_m = [0.1, 0.7]                    # m_u; load.unbalance_kg = m_u / the scenario's radius
unbalance_axial_m = [-0.12, 0.12]              # signed axial position from the drum centre (+: front)
floor_mu = [0.3, 0.5]
[spread]                                       # machine parameter path -> relative half-width:
"suspension.spring_stiffness" = 0.10           # the base value times 1 + U(-h, h)
"tub.shell_mass" = 0.05
[set]                                          # scenario keys applied to every case (as a sweep's)
"run.baseline" = false
```

An ensemble of laundry loads (issue 24) draws loads, not unbalances: with any of
``laundry_dry_kg``, ``water_content`` or ``lump_count`` in [draw], each case is a
``load.model = "laundry"`` load with those drawn (the others the base scenario's) and its own
``lump_seed``; its unbalance is what the program's distribution makes of it (evaluate's
``unbalance_spin_kg_m``, beside its walk). Then the floor and the spread, as below.

Case ``i`` is drawn from its own generator, ``numpy.random.default_rng([seed, i])``, in a
fixed order (unbalance, axial position, floor, then the spread in file order), so a case
does not depend on how many cases are asked for: ``--cases 8`` is the first 8 of 32, and
another seed is another ensemble with the same ranges. The axial position is continuous:
a signed offset x becomes ``load.unbalance_position`` ("front" for x > 0, "rear" for
x < 0, "middle" for 0) and ``machine.set.load.unbalance_axial_offset = |x|``
(washsim3d.machine.params.LoadParams.unbalance_x). Every case resolves to an ordinary
scenario (:attr:`Ensemble.base` with the case's changes, :meth:`Ensemble.scenario`), which a
run directory saves beside its results; each is validated before any run starts. Bad input
is one :class:`~washsim3d.errors.InputError` naming the file, the key, the value and what
is allowed (the CLI exits with code 2).
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator

from washsim3d.errors import InputError
from washsim3d.files import read_toml
from washsim3d.inputs.programs import load_program
from washsim3d.inputs.scenario import (
    ALIASES,
    SCENARIO_KEYS,
    Scenario,
    canonical_key,
    flatten_tables,
    load_scenario,
    pydantic_error,
    scenario_from_dict,
    scenario_keys,
)
from washsim3d.inputs.scenario_schema import Declared, parameter_meta
from washsim3d.quantities import unit_text

MAX_CASES = 10_000
"""The most cases an ensemble may draw (each is validated before any run starts)."""

MAX_SPREAD = 0.5
"""The widest relative half-width of a machine parameter's spread (1 +- 50 %)."""


def _pair(lo: float | None, hi: float | None, unit: str, *, parameter: str | None = None) -> Any:
    """A [low, high] draw range within [lo, hi]; ``parameter``: the machine parameter it draws,
    whose declared range (read when a file is validated) gives lo, hi and the unit instead."""

    def check(value: Any) -> tuple[float, float]:
        low, high, units = lo, hi, unit
        if parameter is not None:
            meta = parameter_meta(parameter)
            low, high, units = meta["ge"], meta["le"], unit_text(meta)
        text = "[low, high] with low <= high" + (
            f", both from {low:g} to {high:g} {units}"
            if low is not None and high is not None
            else f" ({units})"
        )
        ok = (
            isinstance(value, list)
            and len(value) == 2
            and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
            )
        )
        if not ok or value[0] > value[1]:
            raise ValueError(text)
        if (low is not None and value[0] < low) or (high is not None and value[1] > high):
            raise ValueError(text)
        return float(value[0]), float(value[1])

    def declared() -> dict[str, Any]:  # for the file-format reference: the same bounds
        if parameter is not None:
            return {**parameter_meta(parameter), "gt": None, "lt": None}
        return {"unit": unit, "source": "", "ge": lo, "le": hi, "gt": None, "lt": None, "choices": None}

    return Annotated[tuple[float, float], BeforeValidator(check), Declared(declared)]


class DrawSection(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, use_attribute_docstrings=True)

    unbalance_kg_m: _pair(0.0, 5.0, "kg m") = (0.1, 0.7)
    """m_u of each case, drawn uniformly from [low, high]"""
    unbalance_axial_m: _pair(-0.5, 0.5, "m") = (-0.12, 0.12)
    """the unbalance's axial position from the drum's middle (front positive), drawn uniformly"""
    floor_mu: _pair(None, None, "", parameter="floor.friction") = (0.3, 0.5)
    """the floor's friction, drawn uniformly"""
    laundry_dry_kg: _pair(None, None, "", parameter="load.laundry_dry_mass") | None = None
    """a laundry load's dry mass, drawn uniformly: with it (or ``water_content`` or
    ``lump_count``) the cases are loads of lumps (``load.model = "laundry"``), each with its
    own lump seed, and the unbalance is what their distribution makes (no unbalance drawn)"""
    water_content: _pair(None, None, "", parameter="load.water_content") | None = None
    """a laundry load's water per kg of dry cloth, drawn uniformly"""
    lump_count: _pair(None, None, "", parameter="load.lump_count") | None = None
    """a laundry load's number of lumps, a whole number drawn uniformly from [low, high]"""

    @field_validator("lump_count")
    @classmethod
    def _whole(cls, value: tuple[float, float] | None) -> tuple[float, float] | None:
        if value is not None and any(v != int(v) for v in value):
            raise ValueError("[low, high]: whole numbers of lumps")
        return value

    @property
    def loads(self) -> bool:
        """Whether the cases draw laundry loads rather than unbalances."""
        return any(v is not None for v in (self.laundry_dry_kg, self.water_content, self.lump_count))


def _spread_value(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= MAX_SPREAD:
        raise ValueError(f"a relative half-width from 0 to {MAX_SPREAD:g} (0.1: +-10 %)")
    return float(value)


class EnsembleFile(BaseModel):
    """The ensemble file's keys and types (strict: unknown keys and wrong types are refused)."""

    model_config = ConfigDict(extra="forbid", strict=True, use_attribute_docstrings=True)

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")]
    """the ensemble's name (an evaluation's directory is ``runs/evaluate_<name>_s<seed>``)"""
    description: str = ""
    """what the cases are, in a line"""
    scenario: str
    """the base scenario file, relative to the ensemble file"""
    program: str | None = None
    """a program file replacing the base scenario's, relative to the ensemble file"""
    seed: Annotated[int, Field(ge=0)]
    """the draw's seed: the same seed draws the same cases (``evaluate --seed`` redraws)"""
    cases: Annotated[int, Field(ge=1, le=MAX_CASES)]
    """how many cases to draw"""
    draw: DrawSection = DrawSection()
    """the ranges drawn per case"""
    spread: dict[str, Any] = {}
    """machine parameter path = relative half-width (0.1: each case scales it by 1 +- 10 %, at most 0.5)"""
    set: dict[str, Any] = {}
    """scenario key = value, for every case"""

    @field_validator("spread", "set", mode="before")
    @classmethod
    def _flatten(cls, value: Any) -> Any:
        return flatten_tables(value)


def _tables(loc: tuple[Any, ...]) -> tuple[str, list[str]] | None:
    if not loc:
        return "the ensemble file's top level", list(EnsembleFile.model_fields)
    if loc == ("draw",):
        return "[draw]", list(DrawSection.model_fields)
    return None


@dataclass(frozen=True)
class Case:
    """One case: its index, the scenario changes it makes (dotted scenario keys, as a sweep
    point's) and the values drawn (m_u kg m, axial m, mu, spread factors)."""

    index: int
    changes: dict[str, Any]
    drawn: dict[str, float]

    @property
    def case_id(self) -> str:
        digest = hashlib.sha1(json.dumps(self.changes, sort_keys=True).encode()).hexdigest()[:8]
        return f"c{self.index:03d}_{digest}"


@dataclass(frozen=True)
class Ensemble:
    name: str
    base: Scenario
    seed: int
    cases: tuple[Case, ...]
    data: EnsembleFile
    path: Path | None = None

    def scenario(self, case: Case, extra: dict[str, Any] | None = None) -> Scenario:
        """The case as an ordinary scenario (``extra``: more scenario changes, a controller's)."""
        return self.base.with_changes({**case.changes, **(extra or {})})


def _sig(value: float) -> float:
    """``value`` to 6 significant digits: readable scenario files, the same on every machine."""
    return float(f"{value:.6g}")


def draw_cases(data: EnsembleFile, base: Scenario, *, seed: int, count: int) -> tuple[Case, ...]:
    """The first ``count`` cases of the ensemble drawn with ``seed`` (module docstring)."""
    radius = base.params.load.unbalance_radius
    nominal = {path: _nominal(base, path) for path in data.spread}
    cases = []
    for index in range(count):
        rng = np.random.default_rng([seed, index])
        changes: dict[str, Any] = dict(data.set)
        if data.draw.loads:  # the load's own draws; its unbalance is an outcome
            drawn: dict[str, float] = _draw_load(rng, data.draw, base)
            changes.update({f"load.{key}": value for key, value in drawn.items()})
            changes["load.model"] = "laundry"
            mu = _sig(rng.uniform(*data.draw.floor_mu))
        else:  # the order of the draws of every ensemble before issue 24: the same cases
            moment = _sig(rng.uniform(*data.draw.unbalance_kg_m))
            axial = _sig(rng.uniform(*data.draw.unbalance_axial_m))
            mu = _sig(rng.uniform(*data.draw.floor_mu))
            changes["load.unbalance_kg"] = _sig(moment / radius)
            changes["load.unbalance_position"] = "front" if axial > 0 else "rear" if axial < 0 else "middle"
            changes["machine.set.load.unbalance_axial_offset"] = abs(axial)
            drawn = {"unbalance_kg_m": moment, "unbalance_axial_m": axial}
        factors = {path: _sig(1.0 + rng.uniform(-h, h)) for path, h in data.spread.items()}
        changes["floor.mu"] = mu
        for path, factor in factors.items():
            changes[f"machine.set.{path}"] = _sig(nominal[path] * factor)
        drawn["floor_mu"] = mu
        drawn.update({f"spread.{path}": factor for path, factor in factors.items()})
        cases.append(Case(index=index, changes=changes, drawn=drawn))
    return tuple(cases)


def _draw_load(rng: np.random.Generator, draw: DrawSection, base: Scenario) -> dict[str, float]:
    """A laundry case's load (scenario [load] keys): dry mass, water, lump count (each drawn
    where the file gives a range, else the base scenario's), and its own lump seed."""
    load = base.params.load
    dry = _sig(rng.uniform(*draw.laundry_dry_kg)) if draw.laundry_dry_kg else load.laundry_dry_mass
    water = _sig(rng.uniform(*draw.water_content)) if draw.water_content else load.water_content
    if draw.lump_count:
        low, high = math.ceil(draw.lump_count[0]), math.floor(draw.lump_count[1])
        lumps = int(rng.integers(low, high + 1))
    else:
        lumps = load.lump_count
    seed = int(rng.integers(0, 2**31 - 1))
    return {"laundry_dry_kg": dry, "water_content": water, "lump_count": lumps, "lump_seed": seed}


def _nominal(base: Scenario, path: str) -> float:
    node: Any = base.params
    for part in path.split("."):
        node = getattr(node, part)
    return float(node)


def _check_spread(data: EnsembleFile, where: str) -> None:
    fixed = {"load.unbalance_axial_offset", *SCENARIO_KEYS}
    for path, half in data.spread.items():
        key = f'spread."{path}"'
        try:
            meta = parameter_meta(path)
        except (KeyError, AttributeError, TypeError):
            meta = None
        if meta is None or meta.get("choices") is not None:
            raise InputError(
                key,
                half,
                "a numeric machine parameter path (washsim3d.machine.params), e.g. tub.shell_mass",
                where=where,
            )
        if path in fixed:
            raise InputError(
                key, half, "a parameter that [draw] and the scenario keys do not set", where=where
            )
        try:
            _spread_value(half)
        except ValueError as err:
            raise InputError(key, half, str(err), where=where) from None
    keys = scenario_keys()
    drawn = (
        "load.unbalance_kg",
        "load.unbalance_position",
        "floor.mu",
        "machine.set.load.unbalance_axial_offset",
    )
    for key, value in data.set.items():
        if canonical_key(key) in drawn:
            raise InputError(f'set."{key}"', value, "a key the ensemble does not draw", where=where)
        if (
            key in keys
            or key in ALIASES
            or (key.startswith("machine.set.") and len(key) > len("machine.set."))
        ):
            continue
        allowed = "a scenario key: " + ", ".join(keys) + " or machine.set.<parameter path>"
        close = difflib.get_close_matches(key, keys, n=1)
        raise InputError(
            f'set."{key}"', value, allowed + (f" (did you mean {close[0]!r}?)" if close else ""), where=where
        )


def _base(data: EnsembleFile, path: Path, where: str) -> Scenario:
    scenario_path = Path(data.scenario)
    if not scenario_path.is_absolute():
        scenario_path = path.parent / scenario_path
    if not scenario_path.is_file():
        raise InputError(
            "scenario",
            data.scenario,
            "an existing scenario file (relative to the ensemble file)",
            where=where,
        )
    try:
        base = load_scenario(scenario_path)
    except InputError as err:
        raise InputError(
            err.field, err.value, err.allowed, where=f"{err.where or scenario_path} (the scenario of {where})"
        ) from None
    if data.program is None:
        return base
    program_path = Path(data.program)
    if not program_path.is_absolute():
        program_path = path.parent / program_path
    if not program_path.is_file():
        raise InputError(
            "program", data.program, "an existing program file (relative to the ensemble file)", where=where
        )
    try:
        load_program(program_path)
    except InputError as err:
        raise InputError(
            err.field, err.value, err.allowed, where=f"{err.where or program_path} (the program of {where})"
        ) from None
    raw = base.data.model_dump(exclude_none=True)
    raw["program"] = {"file": str(program_path.resolve())}
    raw["name"] = data.name
    try:
        return scenario_from_dict(raw, where=f"{where} (program {data.program})", base_dir=None)
    except InputError as err:
        raise InputError(f"program ({err.field})", data.program, err.allowed, where=err.where) from None


PROGRESS_AFTER_S = 2.0
"""s: a validation of an ensemble's cases that takes longer says how far it is (``say``), every
PROGRESS_EVERY_S (10,000 cases took 133 s without a word)."""
PROGRESS_EVERY_S = 5.0


def progress_note(what: str, total: int, say: Callable[[str], None] | None) -> Callable[[int], None]:
    """A per-item callback: ``say("<what>: i of total")`` once PROGRESS_AFTER_S have passed, then
    every PROGRESS_EVERY_S (nothing without ``say``)."""
    import time

    start = time.monotonic()
    last = [start - PROGRESS_EVERY_S]

    def tick(done: int) -> None:
        now = time.monotonic()
        if say is not None and now - start >= PROGRESS_AFTER_S and now - last[0] >= PROGRESS_EVERY_S:
            last[0] = now
            say(f"{what}: {done} of {total}")

    return tick


def load_ensemble(
    path: str | Path,
    *,
    seed: int | None = None,
    cases: int | None = None,
    say: Callable[[str], None] | None = None,
) -> Ensemble:
    """Read and validate an ensemble file and draw its cases (``seed``, ``cases``: redraw it
    with another seed or count); every case is validated as a scenario before returning
    (``say``: a progress line now and then when that takes long)."""
    path = Path(path)
    where = str(path)
    raw = read_toml(path, what="ensemble")
    try:
        data = EnsembleFile.model_validate(raw)
    except ValidationError as err:
        error = pydantic_error(err, where, tables=_tables)
        if error.field.startswith(("spread.", "set.")):
            table, _, rest = error.field.partition(".")
            error = InputError(f'{table}."{rest}"', error.value, error.allowed, where=where)
        raise error from None
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise InputError("--seed", seed, "a whole number >= 0")
    if cases is not None and (
        isinstance(cases, bool) or not isinstance(cases, int) or not 1 <= cases <= MAX_CASES
    ):
        raise InputError("--cases", cases, f"a whole number from 1 to {MAX_CASES}")
    _check_spread(data, where)
    base = _base(data, path, where)
    half = base.params.drum.half_length
    low, high = data.draw.unbalance_axial_m
    if max(abs(low), abs(high)) > half:
        raise InputError(
            "draw.unbalance_axial_m",
            [low, high],
            f"offsets within the drum, |x| <= {half:g} m (drum.half_length)",
            where=where,
        )
    seed = data.seed if seed is None else seed
    drawn = draw_cases(data, base, seed=seed, count=data.cases if cases is None else cases)
    tick = progress_note(f"validating the cases of {path}", len(drawn), say)
    for case in drawn:
        tick(case.index)
        try:
            base.with_changes(case.changes)
        except InputError as err:
            raise InputError(
                err.field, err.value, err.allowed, where=f"{where}, case {case.index} ({case.drawn})"
            ) from None
    return Ensemble(name=data.name, base=base, seed=seed, cases=drawn, data=data, path=path)
