"""Scenario files (TOML): one walk experiment, validated before any simulation starts.

```toml
name = "walk_nominal"
description = "..."
reproduces = "what in the thesis this reproduces"
[machine]      params = "thesis_2002", set = { "suspension.damper_kind" = "mr" }
[load]         balanced_kg, unbalance_kg, unbalance_radius_m, unbalance_position
[floor]        mu, foot_mu = [4 values], foot_height_offsets_m = [4 values]
[program]      file = "programs/default_1000.toml" (relative to this file) or [[program.segment]],
               spin_rpm (replaces the fastest hold's speed)
[controller]   kind = "passive" | "mr_constant", volts
[physics]      timestep_s, integrator
[run]          duration_s (default: the program), sample_dt_s, baseline
[outputs]      trajectory, recording
```

Errors name the file, the key path, the value and what is allowed (exit code 2).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from washsim3d.errors import InputError
from washsim3d.files import read_toml
from washsim3d.params import MachineParams, override, parameter_set
from washsim3d.programs import Program, Segment, load_program, program_from_dict

NonNegative = Annotated[float, Field(ge=0.0)]
Positive = Annotated[float, Field(gt=0.0)]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class MachineSection(_Section):
    params: str = "thesis_2002"
    set: dict[str, float | int | str | list[float]] = {}


class LoadSection(_Section):
    balanced_kg: NonNegative | None = None
    unbalance_kg: NonNegative | None = None
    unbalance_radius_m: NonNegative | None = None
    unbalance_position: Literal["front", "middle", "rear"] | None = None


class FloorSection(_Section):
    mu: Annotated[float, Field(ge=0.0, le=5.0)] = 0.4
    foot_mu: (
        Annotated[list[Annotated[float, Field(ge=0.0, le=5.0)]], Field(min_length=4, max_length=4)] | None
    ) = None
    foot_height_offsets_m: (
        Annotated[list[Annotated[float, Field(ge=-0.01, le=0.01)]], Field(min_length=4, max_length=4)] | None
    ) = None


class ProgramSection(_Section):
    file: str | None = None
    name: str | None = None
    segment: list[dict[str, Any]] | None = None
    spin_rpm: Annotated[float, Field(gt=0.0, le=1600.0)] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> ProgramSection:
        if (self.file is None) == (self.segment is None):
            raise ValueError("either file = '...' or [[program.segment]] tables, not both or neither")
        return self


class ControllerSection(_Section):
    kind: Literal["passive", "mr_constant"] = "passive"
    volts: Annotated[float, Field(ge=0.0, le=2.25)] = 0.0


class PhysicsSection(_Section):
    timestep_s: Annotated[float, Field(gt=0.0, le=0.005)] = 0.0005
    integrator: Literal["implicitfast", "implicit", "Euler"] = "implicitfast"


class RunSection(_Section):
    duration_s: Positive | None = None
    sample_dt_s: Annotated[float, Field(gt=0.0, le=1.0)] = 0.01
    baseline: bool = True


class OutputsSection(_Section):
    trajectory: bool = True
    recording: bool = True


class ScenarioFile(_Section):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    reproduces: str = ""
    machine: MachineSection = MachineSection()
    load: LoadSection = LoadSection()
    floor: FloorSection = FloorSection()
    program: ProgramSection
    controller: ControllerSection = ControllerSection()
    physics: PhysicsSection = PhysicsSection()
    run: RunSection = RunSection()
    outputs: OutputsSection = OutputsSection()

    @model_validator(mode="after")
    def _cross_fields(self) -> ScenarioFile:
        steps = self.run.sample_dt_s / self.physics.timestep_s
        if abs(steps - round(steps)) > 1e-9 * steps:
            raise ValueError(
                f"run.sample_dt_s = {self.run.sample_dt_s} must be a whole multiple of physics.timestep_s "
                f"= {self.physics.timestep_s}"
            )
        return self


class Scenario:
    """A validated scenario: its file data, the machine parameters and the program."""

    def __init__(
        self, data: ScenarioFile, *, path: Path | None, program: Program, params: MachineParams
    ) -> None:
        self.data = data
        self.path = path
        self.program = program
        self.params = params

    @property
    def name(self) -> str:
        return self.data.name

    @property
    def duration_s(self) -> float:
        return self.data.run.duration_s or self.program.duration_s

    def as_run(self) -> dict[str, Any]:
        """The scenario as run: a self-contained table (the program inline), TOML-writable."""
        data = self.data.model_dump(exclude_none=True)
        data["program"] = {
            "name": self.program.name,
            "segment": [_segment_dict(s) for s in self.program.segments],
        }
        return data

    def with_changes(self, changes: dict[str, Any]) -> Scenario:
        """A copy with dotted scenario keys replaced (``load.unbalance_kg``...), re-validated."""
        data = self.as_run()
        for path, value in changes.items():
            node = data
            parts = path.split(".")
            for part in parts[:-1]:
                node = node.setdefault(part, {})
            node[parts[-1]] = value
        if "program.spin_rpm" in changes:
            data["program"]["spin_rpm"] = changes["program.spin_rpm"]
        return scenario_from_dict(data, where=f"{self.path or self.name} (+ {changes})", base_dir=None)


def _segment_dict(seg: Segment) -> dict[str, Any]:
    keys = {
        "tumble": ("speed_rpm", "turn_s", "pause_s"),
        "hold": ("speed_rpm",),
        "ramp": ("to_rpm",),
        "coast": (),
    }[seg.kind]
    return {"kind": seg.kind, "duration_s": seg.duration_s, **{k: getattr(seg, k) for k in keys}}


def _format_error(err: ValidationError, where: str) -> InputError:
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first["loc"] if not str(p).startswith("function-after"))
    message = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        message = "no such key (check the spelling; see washsim3d/scenario.py for the keys)"
    if first["type"] == "missing":
        message = "a value (the key is required)"
    value = first.get("input")
    if isinstance(value, dict) and first["type"] != "extra_forbidden":
        value = "{...}"
    return InputError(loc or "(top level)", value, message, where=where)


def scenario_from_dict(raw: dict[str, Any], *, where: str, base_dir: Path | None) -> Scenario:
    """Validate a parsed scenario table and resolve its machine and program."""
    try:
        data = ScenarioFile.model_validate(raw)
    except ValidationError as err:
        raise _format_error(err, where) from None
    # --- program
    if data.program.file is not None:
        program_path = Path(data.program.file)
        if not program_path.is_absolute() and base_dir is not None:
            program_path = base_dir / program_path
        if not program_path.exists():
            raise InputError(
                "program.file",
                data.program.file,
                "an existing program file (relative to the scenario file)",
                where=where,
            )
        program = load_program(program_path)
    else:
        program = program_from_dict(
            {"name": data.program.name or data.name, "segment": data.program.segment},
            where=f"{where} [program]",
        )
    if data.program.spin_rpm is not None:
        program = with_spin_speed(program, data.program.spin_rpm)
    # --- machine
    try:
        params = parameter_set(data.machine.params)
    except InputError as err:
        raise InputError("machine.params", err.value, err.allowed, where=where) from None
    changes: dict[str, Any] = dict(data.machine.set)
    scenario_keys = {
        "load.balanced_mass": "load.balanced_kg",
        "load.unbalance_mass": "load.unbalance_kg",
        "load.unbalance_radius": "load.unbalance_radius_m",
        "load.unbalance_position": "load.unbalance_position",
        "floor.friction": "floor.mu",
        "floor.friction_per_foot": "floor.foot_mu",
        "cabinet.foot_height_offsets": "floor.foot_height_offsets_m",
        "physics.timestep": "physics.timestep_s",
        "physics.integrator": "physics.integrator",
    }
    for path, key in scenario_keys.items():
        section, field = key.split(".")
        value = getattr(getattr(data, section), field)
        if value is not None:
            changes[path] = value
    try:
        params = override(params, changes)
    except InputError as err:
        key = (
            f"machine.set.{err.field}"
            if err.field in data.machine.set
            else scenario_keys.get(err.field, err.field)
        )
        raise InputError(key, err.value, err.allowed, where=where) from None
    params = replace(params, name=f"{data.machine.params}+{data.name}")
    # --- cross-field rules
    if params.load.unbalance_radius >= params.drum.radius:
        raise InputError(
            "load.unbalance_radius_m",
            params.load.unbalance_radius,
            f"a radius inside the drum (< {params.drum.radius:g} m)",
            where=where,
        )
    if data.controller.kind == "mr_constant" and params.suspension.damper_kind not in ("mr", "bingham"):
        raise InputError(
            "controller.kind",
            "mr_constant",
            "passive, unless machine.set sets suspension.damper_kind to 'mr' or 'bingham'",
            where=where,
        )
    if data.run.duration_s is not None and data.run.duration_s > program.duration_s + 1e-9:
        raise InputError(
            "run.duration_s",
            data.run.duration_s,
            f"at most the program's length, {program.duration_s:g} s",
            where=where,
        )
    return Scenario(data, path=None, program=program, params=params)


def with_spin_speed(program: Program, spin_rpm: float) -> Program:
    """The program with its fastest hold (and the ramp into it) at ``spin_rpm``."""
    holds = [i for i, s in enumerate(program.segments) if s.kind == "hold"]
    if not holds:
        raise InputError("program.spin_rpm", spin_rpm, "a program with a hold segment")
    fastest = max(holds, key=lambda i: program.segments[i].speed_rpm)
    old = program.segments[fastest].speed_rpm
    segments = list(program.segments)
    segments[fastest] = replace(segments[fastest], speed_rpm=spin_rpm)
    for i, seg in enumerate(segments):
        if seg.kind == "ramp" and seg.to_rpm == old:
            segments[i] = replace(seg, to_rpm=spin_rpm)
    return Program(name=f"{program.name}@{spin_rpm:g}", segments=tuple(segments))


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and resolve a scenario file."""
    path = Path(path)
    raw = read_toml(path, what="scenario")
    scenario = scenario_from_dict(raw, where=str(path), base_dir=path.parent)
    scenario.path = path
    return scenario
