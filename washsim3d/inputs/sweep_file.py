"""The sweep file (``washsim3d sweep SWEEP``; described in washsim3d.studies.sweep): its
pydantic schema and its loader, which validates every grid point as a whole scenario before
any run starts.

Grid and set keys are scenario keys (:func:`washsim3d.inputs.scenario.scenario_keys`); each
value is checked by the scenario's own schema (its ranges read from the quantity
declarations), so the sweep file declares no range of its own. An error names the sweep
file, the key path (``grid."load.unbalance_kg"``), the run, the value and what is allowed.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from washsim3d.errors import InputError
from washsim3d.files import read_toml
from washsim3d.inputs.scenario import (
    ALIASES,
    Scenario,
    flatten_tables,
    load_scenario,
    pydantic_error,
    scenario_keys,
)


@dataclass(frozen=True)
class SweepRun:
    run_id: str
    changes: dict[str, Any]


@dataclass(frozen=True)
class Sweep:
    name: str
    base: Scenario
    runs: tuple[SweepRun, ...]
    grid_keys: tuple[str, ...]


MAX_RUNS = 10_000
"""The most grid points a sweep may have (each is validated before any run starts)."""


class SweepFile(BaseModel):
    """The sweep file's keys and types (strict: unknown keys and wrong types are refused)."""

    model_config = ConfigDict(extra="forbid", strict=True, use_attribute_docstrings=True)

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")] | None = None
    """the sweep's name (default: the file's); its directory is ``runs/<name>`` by default"""
    description: str = ""
    """what it sweeps, in a line"""
    scenario: str
    """the base scenario file, relative to the sweep file"""
    grid: Annotated[dict[str, Annotated[list[Any], Field(min_length=1)]], Field(min_length=1)]
    """scenario key = list of values (``"load.unbalance_kg" = [0.5, 1.0]``); every combination is a run"""
    set: dict[str, Any] = {}
    """scenario key = value, for every run (``"run.baseline" = false``)"""

    @field_validator("grid", "set", mode="before")
    @classmethod
    def _flatten(cls, value: Any) -> Any:
        return flatten_tables(value)


def _sweep_tables(loc: tuple[Any, ...]) -> tuple[str, list[str]] | None:
    return ("the sweep file's top level", list(SweepFile.model_fields)) if not loc else None


def _check_key(key: str, values: Any, table: str, *, where: str) -> None:
    """A grid or set key must be a scenario key (``section.key`` or ``machine.set.<parameter>``)."""
    keys = scenario_keys()
    if key in keys or key in ALIASES or (key.startswith("machine.set.") and len(key) > len("machine.set.")):
        return
    allowed = "a scenario key: " + ", ".join(keys) + " or machine.set.<parameter path>"
    close = difflib.get_close_matches(key, keys, n=1)
    if close:
        allowed += f" (did you mean {close[0]!r}?)"
    raise InputError(f'{table}."{key}"', values, allowed, where=where)


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every grid point is validated as a scenario up front.

    Errors name the sweep file, the key path (``grid."load.unbalance_kg"``; a grid point's
    error also names the run and its values), the value and what is allowed.
    """
    path = Path(path)
    where = str(path)
    raw = read_toml(path, what="sweep")
    try:
        data = SweepFile.model_validate(raw)
    except ValidationError as err:
        error = pydantic_error(err, where, tables=_sweep_tables)
        if error.field.startswith(("grid.", "set.")):  # quote the scenario key: grid."load.x"
            table, _, rest = error.field.partition(".")
            key, bracket, index = rest.partition("[")
            error = InputError(f'{table}."{key}"{bracket}{index}', error.value, error.allowed, where=where)
        raise error from None
    base_path = Path(data.scenario)
    if not base_path.is_absolute():
        base_path = path.parent / base_path
    if not base_path.is_file():
        raise InputError(
            "scenario", data.scenario, "an existing scenario file (relative to the sweep file)", where=where
        )
    try:
        base = load_scenario(base_path)
    except InputError as err:
        raise InputError(
            err.field, err.value, err.allowed, where=f"{err.where or base_path} (the scenario of {path})"
        ) from None
    for key, values in data.grid.items():
        _check_key(key, values, "grid", where=where)
        for i, value in enumerate(values):
            for j in range(i):
                if values[j] == value:
                    raise InputError(
                        f'grid."{key}"[{i}]', value, f"distinct values (the same as [{j}])", where=where
                    )
    for key, value in data.set.items():
        _check_key(key, value, "set", where=where)
        if key in data.grid:
            raise InputError(f'set."{key}"', value, "a key that [grid] does not sweep", where=where)
    keys = tuple(data.grid)
    count = math.prod(len(v) for v in data.grid.values())
    if count > MAX_RUNS:
        raise InputError("grid", f"{count} runs", f"at most {MAX_RUNS} grid points", where=where)
    runs = []
    for index, combo in enumerate(itertools.product(*(data.grid[k] for k in keys))):
        point = dict(zip(keys, combo, strict=True))
        changes = {**data.set, **point}
        digest = hashlib.sha1(json.dumps(changes, sort_keys=True).encode()).hexdigest()[:8]
        try:
            base.with_changes(changes)  # validate every run before any starts
        except InputError as err:
            raise _point_error(
                err, point, data.set, where=f"{path}, run {index:04d} of {count} ({point})"
            ) from None
        runs.append(SweepRun(run_id=f"{index:04d}_{digest}", changes=changes))
    return Sweep(name=data.name or path.stem, base=base, runs=tuple(runs), grid_keys=keys)


def _point_error(err: InputError, point: dict[str, Any], fixed: dict[str, Any], *, where: str) -> InputError:
    """A grid point's scenario error, named on the sweep key that set the bad value if one did."""
    for table, keys in (("grid", point), ("set", fixed)):
        for key in keys:
            if err.field == key or err.field.startswith((key + "[", key + ".", key + " ")):
                return InputError(f'{table}."{key}"', err.value, err.allowed, where=where)
    return InputError(err.field, err.value, err.allowed, where=where)
