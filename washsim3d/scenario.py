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
[controller]   kind = one of washsim3d.controllers.CONTROLLERS (default "passive"),
               ctrl_dt_s (control period, a whole multiple of physics.timestep_s; not for
               passive / mr_constant) and the kind's own gains (optional, defaults of
               washsim3d.controllers), see CONTROLLER_SECTIONS:
                 mr_constant: volts          mr_scheduled: speeds_rpm, volts (lists; absent:
                 designed on the SDOF twin)  skyhook_on_off: v_high, v_low
                 skyhook_continuous: c_sky, newton_per_volt     groundhook: v_high
                 bang_bang: g_factor         clipped_optimal: q_x, q_v, r      lyapunov: -
                 acceleration_feedback: gain, tau               repetitive: gain, tau, q_tau
[physics]      timestep_s, integrator
[run]          duration_s (default: the program), sample_dt_s, baseline
[outputs]      trajectory, recording
```

Every key, type and range is checked by pydantic (strict types, unknown keys refused);
then the cross-field rules (:func:`scenario_from_dict`): the sample and control periods are
whole multiples of the physics step, an active loop's step is short enough, semi-active
laws have an MR damper, the unbalance and laundry lie inside the drum, and every program
speed is within the drive's reach (:class:`DriveReach`). Errors are one
:class:`~washsim3d.errors.InputError` naming the file, the key path, the value and what
is allowed (the CLI exits with code 2).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
)

from washsim3d.drive import RPM, MotorParams
from washsim3d.elements import VOLTAGE_RANGE
from washsim3d.errors import InputError
from washsim3d.files import read_toml
from washsim3d.params import MachineParams, override, parameter_set
from washsim3d.programs import MAX_SPEED_RPM, Program, Segment, load_program, program_from_dict

if TYPE_CHECKING:
    from washsim3d.controllers import Controller

V_MAX = VOLTAGE_RANGE[1]
"""V: the MR damper's command range is 0 to V_MAX."""
ACTIVE_KINDS = ("acceleration_feedback", "repetitive")
SEMI_ACTIVE_DAMPERS = ("mr", "bingham")


# --- value types ------------------------------------------------------------------------------


def _range_text(ge: float | None, gt: float | None, le: float | None, lt: float | None, unit: str) -> str:
    unit = f" {unit}" if unit else ""
    if ge is not None and le is not None:
        return f"a number from {ge:g} to {le:g}{unit}"
    parts = []
    if ge is not None:
        parts.append(f">= {ge:g}")
    if gt is not None:
        parts.append(f"> {gt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    return ("a finite number " + " and ".join(parts)).strip() + unit


def number(
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    unit: str = "",
) -> Any:
    """A float field (TOML integers accepted) with its range and unit in every error."""
    text = _range_text(ge, gt, le, lt, unit)

    def check(value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ValueError(text)
        bad = (
            (ge is not None and not value >= ge)
            or (gt is not None and not value > gt)
            or (le is not None and not value <= le)
            or (lt is not None and not value < lt)
        )
        if bad:
            raise ValueError(text)
        return float(value)

    return Annotated[float, BeforeValidator(check)]


Kilograms = number(ge=0.0, unit="kg")
Friction = number(ge=0.0, le=5.0)
Volts = number(ge=0.0, le=V_MAX, unit="V")
ControlPeriod = number(gt=0.0, le=0.1, unit="s")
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
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class MachineSection(_Section):
    params: str = "thesis_2002"
    set: dict[str, Any] = {}

    @field_validator("set", mode="before")
    @classmethod
    def _flatten(cls, value: Any) -> Any:
        return flatten_tables(value)


class LoadSection(_Section):
    balanced_kg: Kilograms | None = None
    unbalance_kg: Kilograms | None = None
    unbalance_radius_m: number(ge=0.0, unit="m") | None = None
    unbalance_position: Literal["front", "middle", "rear"] | None = None


class FloorSection(_Section):
    mu: Friction = 0.4
    foot_mu: Annotated[list[Friction], FourValues] | None = None
    foot_height_offsets_m: Annotated[list[number(ge=-0.01, le=0.01, unit="m")], FourValues] | None = None


class ProgramSection(_Section):
    file: str | None = None
    name: str | None = None
    segment: list[Any] | None = None
    spin_rpm: number(gt=0.0, le=MAX_SPEED_RPM, unit="rpm") | None = None


# --- the controller: one table per kind ---------------------------------------------------------


class _Controller(_Section):
    def gains(self) -> dict[str, Any]:
        """The kind's gains given in the file (the rest keep washsim3d.controllers' defaults)."""
        return self.model_dump(exclude_none=True, exclude={"kind", "ctrl_dt_s"})


class PassiveController(_Controller):
    kind: Literal["passive"] = "passive"


class ConstantVoltageController(_Controller):
    kind: Literal["mr_constant"] = "mr_constant"
    volts: Volts = 0.0


class ScheduledController(_Controller):
    kind: Literal["mr_scheduled"] = "mr_scheduled"
    speeds_rpm: Annotated[list[number(ge=0.0, le=MAX_SPEED_RPM, unit="rpm")], Field(min_length=1)] | None = (
        None
    )
    volts: Annotated[list[Volts], Field(min_length=1)] | None = None
    ctrl_dt_s: ControlPeriod | None = None


class SkyhookOnOffController(_Controller):
    kind: Literal["skyhook_on_off"] = "skyhook_on_off"
    v_high: Volts | None = None
    v_low: Volts | None = None
    ctrl_dt_s: ControlPeriod | None = None


class SkyhookContinuousController(_Controller):
    kind: Literal["skyhook_continuous"] = "skyhook_continuous"
    c_sky: number(ge=0.0, unit="N s/m") | None = None
    newton_per_volt: number(gt=0.0, unit="N/V") | None = None
    ctrl_dt_s: ControlPeriod | None = None


class GroundhookController(_Controller):
    kind: Literal["groundhook"] = "groundhook"
    v_high: Volts | None = None
    ctrl_dt_s: ControlPeriod | None = None


class LyapunovController(_Controller):
    kind: Literal["lyapunov"] = "lyapunov"
    ctrl_dt_s: ControlPeriod | None = None


class BangBangController(_Controller):
    kind: Literal["bang_bang"] = "bang_bang"
    g_factor: number(ge=0.0) | None = None
    ctrl_dt_s: ControlPeriod | None = None


class ClippedOptimalController(_Controller):
    kind: Literal["clipped_optimal"] = "clipped_optimal"
    q_x: number(ge=0.0) | None = None
    q_v: number(ge=0.0) | None = None
    r: number(gt=0.0) | None = None
    ctrl_dt_s: ControlPeriod | None = None


class AccelerationFeedbackController(_Controller):
    kind: Literal["acceleration_feedback"] = "acceleration_feedback"
    gain: number(ge=0.0, unit="kg") | None = None
    tau: number(gt=0.0, unit="s") | None = None
    ctrl_dt_s: ControlPeriod | None = None


class RepetitiveController(_Controller):
    kind: Literal["repetitive"] = "repetitive"
    gain: number(ge=0.0, unit="kg") | None = None
    tau: number(gt=0.0, unit="s") | None = None
    q_tau: number(gt=0.0, unit="s") | None = None
    ctrl_dt_s: ControlPeriod | None = None


CONTROLLER_SECTIONS: dict[str, type[_Controller]] = {
    "passive": PassiveController,
    "mr_constant": ConstantVoltageController,
    "mr_scheduled": ScheduledController,
    "skyhook_on_off": SkyhookOnOffController,
    "skyhook_continuous": SkyhookContinuousController,
    "groundhook": GroundhookController,
    "lyapunov": LyapunovController,
    "bang_bang": BangBangController,
    "clipped_optimal": ClippedOptimalController,
    "acceleration_feedback": AccelerationFeedbackController,
    "repetitive": RepetitiveController,
}
"""The ``[controller]`` table of each kind of washsim3d.controllers.CONTROLLERS (a test keeps
the two lists and each kind's gains in step)."""


def _controller_kind(value: Any) -> str | None:
    kind = value.get("kind", "passive") if isinstance(value, dict) else getattr(value, "kind", None)
    return kind if isinstance(kind, str) else None


ControllerSection = Annotated[
    Union[tuple(Annotated[cls, Tag(kind)] for kind, cls in CONTROLLER_SECTIONS.items())],  # noqa: UP007
    Discriminator(_controller_kind),
]


WALK_TIMESTEP_S = 0.000125
"""s: the default step of a walk experiment, chosen by ``washsim3d step-study`` (README,
"Physics step"): the coarsest whose tub amplitude and walk path are within 1 % of a 4x
finer step. The machine's own default (0.5 ms, washsim3d.params) converges the tub
amplitude (0.03 %) but not the walk (soft-contact sliding converges at first order)."""


class PhysicsSection(_Section):
    timestep_s: number(gt=0.0, le=0.005, unit="s") = WALK_TIMESTEP_S
    integrator: Literal["implicitfast", "implicit", "Euler"] = "implicitfast"


class RunSection(_Section):
    duration_s: number(gt=0.0, unit="s") | None = None
    sample_dt_s: number(gt=0.0, le=1.0, unit="s") = 0.01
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
    controller: ControllerSection = PassiveController()
    physics: PhysicsSection = PhysicsSection()
    run: RunSection = RunSection()
    outputs: OutputsSection = OutputsSection()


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
    "floor.friction": "floor.mu",
    "floor.friction_per_foot": "floor.foot_mu",
    "cabinet.foot_height_offsets": "floor.foot_height_offsets_m",
    "physics.timestep": "physics.timestep_s",
    "physics.integrator": "physics.integrator",
}
"""Machine parameters (washsim3d.params paths) a scenario sets with its own keys."""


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


# --- the scenario -----------------------------------------------------------------------------


class Scenario:
    """A validated scenario: its file data, the machine parameters and the program."""

    def __init__(
        self, data: ScenarioFile, *, path: Path | None, program: Program, params: MachineParams
    ) -> None:
        self.data = data
        self.path = path
        self.program = program
        self.params = params
        self._schedule: tuple[Any, Any] | None = None

    @property
    def name(self) -> str:
        return self.data.name

    @property
    def duration_s(self) -> float:
        return self.data.run.duration_s or self.program.duration_s

    def controller(self) -> Controller:
        """A new controller object of the ``[controller]`` table, designed on
        ``params.to_sdof()`` (washsim3d.compare.make_controller); an ``mr_scheduled`` table
        designed here is kept for the next call (the baseline uses the same table)."""
        from washsim3d.compare import design_schedule, make_controller

        section = self.data.controller
        gains = section.gains()
        ctrl_dt = getattr(section, "ctrl_dt_s", None)
        if section.kind == "mr_scheduled" and not gains:
            if self._schedule is None:
                self._schedule = design_schedule(self.params)
            return make_controller(section.kind, self.params, schedule=self._schedule, ctrl_dt=ctrl_dt)
        return make_controller(section.kind, self.params, gains=gains, ctrl_dt=ctrl_dt)

    def as_run(self) -> dict[str, Any]:
        """The scenario as run: a self-contained table (the program inline), TOML-writable."""
        data = self.data.model_dump(exclude_none=True)
        data["program"] = {
            "name": self.program.name,
            "segment": [_segment_dict(s) for s in self.program.segments],
        }
        return data

    def with_changes(self, changes: dict[str, Any]) -> Scenario:
        """A copy with dotted scenario keys replaced (``load.unbalance_kg``, ``machine.set.<path>``,
        ``controller.kind``...), re-validated. A new ``controller.kind`` starts from that
        kind's defaults (the old kind's gains do not carry over)."""
        data = self.as_run()
        where = f"{self.path or self.name} (+ {changes})"
        kind = changes.get("controller.kind")
        if kind is not None and kind != data.get("controller", {}).get("kind", "passive"):
            data["controller"] = {"kind": kind}
        for path, value in changes.items():
            section, _, key = path.partition(".")
            if section == "machine" and key.startswith("set."):
                data.setdefault("machine", {}).setdefault("set", {})[key.removeprefix("set.")] = value
                continue
            node = data.setdefault(section, {}) if section in SECTIONS or section == "controller" else None
            if not isinstance(node, dict) or not key or "." in key:
                raise InputError(path, value, "a scenario key: " + ", ".join(scenario_keys()), where=where)
            node[key] = value
        return scenario_from_dict(data, where=where, base_dir=None)


def _segment_dict(seg: Segment) -> dict[str, Any]:
    keys = {
        "tumble": ("speed_rpm", "turn_s", "pause_s"),
        "hold": ("speed_rpm",),
        "ramp": ("to_rpm",),
        "coast": (),
    }[seg.kind]
    return {"kind": seg.kind, "duration_s": seg.duration_s, **{k: getattr(seg, k) for k in keys}}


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
        message = f"a list of {'at least ' if kind == 'too_short' else ''}{size} value(s)"
        if loc[-1] in ("foot_mu", "foot_height_offsets_m"):
            message = "a list of 4 values, one per foot (order washsim3d.names.FEET)"
    elif kind == "literal_error":
        message = "one of " + first["msg"].removeprefix("Input should be ")
    elif _TYPE_TEXT.get(kind):
        message = _TYPE_TEXT[kind]
    else:
        message = message[:1].lower() + message[1:]
    if isinstance(value, dict) and kind not in ("extra_forbidden",):
        value = "{...}"
    return InputError(field or "(top level)", value, message, where=where)


# --- the drive's reach ------------------------------------------------------------------------


@dataclass(frozen=True)
class DriveReach:
    """What the drum drive (washsim3d.drive, thesis section 3.3) can do on this machine.

    The motor's torque is at most T = K_T i_max (4 N m/A x 7 A = 28 N m; the voltage limit
    of eq. 3.31 is i_max R + K_m w, so the current limit, not the voltage, binds). Against it:
    the bearing damping B = B0 + B1 m_b (coast-down fit, washsim3d.params.DrumParams), the
    drum's inertia J = J_dsm + j m_b + m_u r_u^2 (eq. 3.24) when it speeds up, and the
    unbalance's gravity torque m_u g r_u, which the motor must lift over the top from rest.
    Steady speed: B w <= T (the gravity torque averages out over a turn); a ramp:
    J dw/dt + B w <= T at its end.
    """

    torque_max: float  # N m
    bearing: float  # N m s/rad
    inertia: float  # kg m^2
    lift_torque: float  # N m

    @classmethod
    def of(cls, params: MachineParams, motor: MotorParams | None = None) -> DriveReach:
        motor = motor or MotorParams()
        d, load = params.drum, params.load
        return cls(
            torque_max=motor.torque_constant * motor.current_limit,
            bearing=d.bearing_damping + d.bearing_damping_per_kg * load.balanced_mass,
            inertia=d.axial_inertia
            + laundry_inertia_per_kg(params) * load.balanced_mass
            + load.unbalance_mass * load.unbalance_radius**2,
            lift_torque=load.unbalance_mass * params.physics.gravity * load.unbalance_radius,
        )

    @property
    def steady_rpm(self) -> float:
        """The fastest speed the motor holds against the bearing damping, rpm."""
        return self.torque_max / self.bearing / RPM if self.bearing > 0 else math.inf

    def ramp_limit_rpm(self, from_rpm: float, to_rpm: float, duration_s: float) -> float:
        """The farthest ``to_rpm`` a ramp from ``from_rpm`` in ``duration_s`` can follow
        (upwards: J a + B w <= T; downwards: J a - B w <= T, braking)."""
        w0, j = from_rpm * RPM, self.inertia / duration_s
        if to_rpm >= from_rpm:
            return (self.torque_max + j * w0) / (j + self.bearing) / RPM
        return max(0.0, (j * w0 - self.torque_max) / (j + self.bearing) / RPM)

    def text(self) -> str:
        return (
            f"K_T i_max = {self.torque_max:g} N m against B = {self.bearing:.4g} N m s/rad, "
            f"J = {self.inertia:.3g} kg m^2"
        )


def laundry_inertia_per_kg(params: MachineParams) -> float:
    """Axial inertia per kg of the balanced laundry: the thin cylindrical shell with end caps of
    washsim3d.model (radius load.laundry_radius, length 1.8 drum.half_length), kg m^2/kg."""
    r, length = params.load.laundry_radius, 1.8 * params.drum.half_length
    side, caps = 2 * math.pi * r * length, 2 * math.pi * r**2
    return (side * r**2 + caps * r**2 / 2) / (side + caps)


# --- validation -------------------------------------------------------------------------------


def scenario_from_dict(raw: dict[str, Any], *, where: str, base_dir: Path | None) -> Scenario:
    """Validate a parsed scenario table and resolve its machine and program.

    Every rule runs here, before any simulation: types and ranges (pydantic), then the
    program, the machine parameters and the cross-field rules; the MuJoCo model is
    compiled and the controller built once, so that nothing a run does later can fail on
    input.
    """
    if not isinstance(raw, dict):
        raise InputError("(top level)", raw, "a table of scenario keys", where=where)
    try:
        data = ScenarioFile.model_validate(raw)
    except ValidationError as err:
        raise pydantic_error(err, where) from None
    program, replaced = _program(data, where=where, base_dir=base_dir)
    params = _machine(data, where=where)
    _check_rules(data, params, program, replaced, where=where)
    return Scenario(data, path=None, program=program, params=params)


def _program(data: ScenarioFile, *, where: str, base_dir: Path | None) -> tuple[Program, set[int]]:
    section = data.program
    if section.file is not None and section.segment is not None:
        raise InputError(
            "program.file",
            section.file,
            "either file = '...' or [[program.segment]] tables, not both",
            where=where,
        )
    if section.file is None and section.segment is None:
        raise InputError(
            "program", "{...}", "file = '...' (a program file) or [[program.segment]] tables", where=where
        )
    if section.file is not None:
        if section.name is not None:
            raise InputError(
                "program.name", section.name, "a name only with inline [[program.segment]]", where=where
            )
        path = Path(section.file)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.is_file():
            raise InputError(
                "program.file",
                section.file,
                "an existing program file (relative to the scenario file)",
                where=where,
            )
        try:
            program = load_program(path)
        except InputError as err:  # named in the program file, which this scenario names
            raise InputError(
                err.field, err.value, err.allowed, where=f"{err.where or path} (program.file of {where})"
            ) from None
    else:
        try:
            program = program_from_dict(
                {"name": section.name or data.name, "segment": section.segment}, where=where
            )
        except InputError as err:
            raise InputError(f"program.{err.field}", err.value, err.allowed, where=where) from None
    replaced: set[int] = set()
    if section.spin_rpm is not None:
        program, replaced = with_spin_speed(program, section.spin_rpm, where=where)
    return program, replaced


def _segment_key(data: ScenarioFile, index: int, key: str) -> str:
    where = f" (in {data.program.file})" if data.program.file is not None else ""
    return f"program.segment[{index}].{key}{where}"


def _machine(data: ScenarioFile, *, where: str) -> MachineParams:
    try:
        params = parameter_set(data.machine.params)
    except InputError as err:
        raise InputError("machine.params", err.value, err.allowed, where=where) from None
    given = dict(data.machine.set)
    for path, value in given.items():
        if path in SCENARIO_KEYS:
            raise InputError(
                f"machine.set.{path}",
                value,
                f"a parameter the scenario does not set: use {SCENARIO_KEYS[path]}",
                where=where,
            )
    changes: dict[str, Any] = dict(given)
    for path, key in SCENARIO_KEYS.items():
        section, field = key.split(".")
        value = getattr(getattr(data, section), field)
        if value is not None:
            changes[path] = value
    try:
        params = override(params, changes)
    except InputError as err:
        key = f"machine.set.{err.field}" if err.field in given else SCENARIO_KEYS.get(err.field, err.field)
        raise InputError(key, err.value, err.allowed, where=where) from None
    return replace(params, name=f"{data.machine.params}+{data.name}")


def _param_key(data: ScenarioFile, path: str) -> str:
    """The key a user writes for machine parameter ``path``."""
    if path in SCENARIO_KEYS:
        return SCENARIO_KEYS[path]
    return f"machine.set.{path}"


def _multiple(value: float, step: float) -> bool:
    ratio = value / step
    return ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) <= 1e-6 * ratio


def _check_rules(
    data: ScenarioFile, params: MachineParams, program: Program, replaced: set[int], *, where: str
) -> None:
    def fail(key: str, value: Any, allowed: str) -> None:
        raise InputError(key, value, allowed, where=where)

    step = data.physics.timestep_s
    # --- time steps
    if params.physics.friction_timeconst < 2 * step:
        fail(
            "physics.timestep_s",
            step,
            f"<= {params.physics.friction_timeconst / 2:g} s: half of physics.friction_timeconst = "
            f"{params.physics.friction_timeconst:g} s (MuJoCo's rule for the dampers' dry friction)",
        )
    if params.cabinet.foot_timeconst < 2 * step:
        fail(
            "physics.timestep_s",
            step,
            f"<= {params.cabinet.foot_timeconst / 2:g} s: half of cabinet.foot_timeconst = "
            f"{params.cabinet.foot_timeconst:g} s (the foot contacts' time constant)",
        )
    if not _multiple(data.run.sample_dt_s, step):
        fail("run.sample_dt_s", data.run.sample_dt_s, f"a whole multiple of physics.timestep_s = {step:g} s")
    if data.run.duration_s is not None:
        if data.run.duration_s > program.duration_s + 1e-9:
            fail(
                "run.duration_s",
                data.run.duration_s,
                f"at most the program's length, {program.duration_s:g} s",
            )
        if data.run.duration_s < data.run.sample_dt_s:
            fail("run.duration_s", data.run.duration_s, f">= run.sample_dt_s = {data.run.sample_dt_s:g} s")
    # --- geometry: the laundry inside the drum, the drum inside the tub
    load, drum = params.load, params.drum
    if load.unbalance_radius >= drum.radius:
        fail(
            "load.unbalance_radius_m",
            load.unbalance_radius,
            f"a radius inside the drum (< {drum.radius:g} m, drum.radius)",
        )
    if load.laundry_radius > drum.radius:
        fail(
            _param_key(data, "load.laundry_radius"),
            load.laundry_radius,
            f"<= drum.radius = {drum.radius:g} m",
        )
    if load.unbalance_axial_offset > drum.half_length:
        fail(
            _param_key(data, "load.unbalance_axial_offset"),
            load.unbalance_axial_offset,
            f"<= drum.half_length = {drum.half_length:g} m (inside the drum)",
        )
    if drum.radius >= params.tub.radius:
        fail(_param_key(data, "drum.radius"), drum.radius, f"< tub.radius = {params.tub.radius:g} m")
    # --- the drive
    bearing = drum.bearing_damping + drum.bearing_damping_per_kg * load.balanced_mass
    if bearing <= 0:
        limit = (
            -drum.bearing_damping / drum.bearing_damping_per_kg if drum.bearing_damping_per_kg < 0 else None
        )
        fail(
            _param_key(data, "load.balanced_mass"),
            load.balanced_mass,
            "a load whose fitted bearing damping B = B0 + B1 m_b stays > 0"
            + (f": < {limit:.1f} kg" if limit is not None else ""),
        )
    _check_drive(data, params, program, replaced, fail)
    # --- the controller
    _check_controller(data, params, fail)
    # --- backstops: the model compiles and the controller builds (cheap kinds) with these values
    from washsim3d.model import build_model

    try:
        build_model(params)
    except InputError as err:
        fail(_param_key(data, err.field), err.value, err.allowed)
    section = data.controller
    if section.kind != "mr_scheduled" or section.gains():
        from washsim3d.compare import make_controller

        try:
            make_controller(
                section.kind, params, gains=section.gains(), ctrl_dt=getattr(section, "ctrl_dt_s", None)
            )
        except InputError as err:
            fail(f"controller.{err.field.rpartition('.')[2]}", err.value, err.allowed)
        except (ArithmeticError, ValueError) as err:  # a gain set the design cannot solve
            fail("controller", section.gains(), f"gains {section.kind} can be designed with ({err})")


def _check_drive(
    data: ScenarioFile, params: MachineParams, program: Program, replaced: set[int], fail: Any
) -> None:
    reach = DriveReach.of(params)
    if reach.lift_torque >= reach.torque_max:
        fail(
            "load.unbalance_kg",
            params.load.unbalance_mass,
            f"an unbalance the motor can lift: m_u g r_u < K_T i_max = {reach.torque_max:g} N m, "
            f"here {reach.lift_torque:.3g} N m at r_u = {params.load.unbalance_radius:g} m "
            f"(at most {reach.torque_max / (params.physics.gravity * params.load.unbalance_radius):.3g} kg)"
            if params.load.unbalance_radius > 0
            else "an unbalance the motor can lift",
        )
    steady = min(MAX_SPEED_RPM, reach.steady_rpm)
    why = (
        f"the machine's rated maximum; the drive's own reach is {reach.steady_rpm:.0f} rpm"
        if reach.steady_rpm >= MAX_SPEED_RPM
        else f"the drive's reach: B w <= {reach.text()}"
    )
    speed = 0.0
    for i, seg in enumerate(program.segments):
        key = {"tumble": "speed_rpm", "hold": "speed_rpm", "ramp": "to_rpm"}.get(seg.kind)
        named = "program.spin_rpm" if i in replaced else None
        if key is not None:
            value = getattr(seg, key)
            if value > steady + 1e-9:
                fail(named or _segment_key(data, i, key), value, f"a speed <= {steady:.0f} rpm ({why})")
        if seg.kind == "ramp":
            limit = reach.ramp_limit_rpm(speed, seg.to_rpm, seg.duration_s)
            up = seg.to_rpm >= speed
            if (up and seg.to_rpm > limit + 1e-6) or (not up and seg.to_rpm < limit - 1e-6):
                fail(
                    named or _segment_key(data, i, "to_rpm"),
                    seg.to_rpm,
                    f"a ramp the drive can follow from {speed:g} rpm in duration_s = {seg.duration_s:g} s: "
                    f"{'at most' if up else 'at least'} {limit:.0f} rpm "
                    f"(J dw/dt {'+' if up else '-'} B w <= {reach.text()}), or a longer duration_s",
                )
        speed = {"tumble": 0.0, "hold": seg.speed_rpm, "ramp": seg.to_rpm, "coast": 0.0}[seg.kind]


def _check_controller(data: ScenarioFile, params: MachineParams, fail: Any) -> None:
    from washsim3d.compare import ACTIVE_DT

    section = data.controller
    kind = section.kind
    damper = params.suspension.damper_kind
    damper_key = "machine.set.suspension.damper_kind"
    if kind not in ("passive", *ACTIVE_KINDS) and damper not in SEMI_ACTIVE_DAMPERS:
        fail(
            "controller.kind",
            kind,
            f"passive or an active law (acceleration_feedback, repetitive): a semi-active {kind} needs "
            f"an MR damper, {damper_key} = 'mr' or 'bingham' (here {damper!r})",
        )
    if kind in ACTIVE_KINDS and damper == "mr":
        fail(
            "controller.kind",
            kind,
            f"a semi-active law with {damper_key} = 'mr': the simulation applies no active force "
            "through the Spencer MR dampers (use 'viscous', 'friction' or 'bingham' with an active law)",
        )
    ctrl_dt = getattr(section, "ctrl_dt_s", None)
    step = data.physics.timestep_s
    if ctrl_dt is not None and not _multiple(ctrl_dt, step):
        fail("controller.ctrl_dt_s", ctrl_dt, f"a whole multiple of physics.timestep_s = {step:g} s")
    if isinstance(section, SkyhookOnOffController):
        high = section.v_high if section.v_high is not None else V_MAX
        if section.v_low is not None and section.v_low > high:
            fail("controller.v_low", section.v_low, f"<= controller.v_high = {high:g} V")
    if isinstance(section, ScheduledController) and (section.speeds_rpm is None) != (section.volts is None):
        missing = "volts" if section.volts is None else "speeds_rpm"
        fail(f"controller.{missing}", None, "a list beside the other (the table: speeds_rpm and volts)")
    if isinstance(section, ScheduledController) and section.speeds_rpm is not None:
        speeds = section.speeds_rpm
        if len(speeds) != len(section.volts or []):
            fail(
                "controller.volts",
                section.volts,
                f"{len(speeds)} voltages, one per speed in controller.speeds_rpm",
            )
        if any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
            fail("controller.speeds_rpm", speeds, "increasing speeds")
    if kind in ACTIVE_KINDS:
        period = ctrl_dt if ctrl_dt is not None else ACTIVE_DT
        if not _multiple(period, step):
            fail(
                "physics.timestep_s",
                step,
                f"a step that divides the {kind} control period controller.ctrl_dt_s = {period:g} s"
                + (" (its default)" if ctrl_dt is None else "")
                + f", e.g. physics.timestep_s = {period:g}",
            )
        gain = section.gain if section.gain is not None else 170.0
        tau = section.tau if section.tau is not None else 0.0002
        mass = params.suspended_mass - (params.load.unbalance_mass if data.run.baseline else 0.0)
        bound = 2 * tau / (1 + gain / mass)
        if not period < bound:
            fail(
                "controller.ctrl_dt_s",
                period,
                f"< 2 tau / (1 + K/M) = {bound:.3g} s, the {kind} loop's stability limit "
                f"(controller.tau = {tau:g} s, controller.gain K = {gain:g} kg, M = {mass:.4g} kg"
                + (" without the unbalance, for the baseline" if data.run.baseline else "")
                + "): a shorter controller.ctrl_dt_s and physics.timestep_s, a longer tau or a smaller gain",
            )


def with_spin_speed(program: Program, spin_rpm: float, *, where: str = "") -> tuple[Program, set[int]]:
    """The program with its fastest hold (and the ramp into it) at ``spin_rpm``, and the
    indices of the segments changed."""
    holds = [i for i, s in enumerate(program.segments) if s.kind == "hold"]
    if not holds:
        raise InputError("program.spin_rpm", spin_rpm, "a program with a hold segment", where=where)
    fastest = max(holds, key=lambda i: program.segments[i].speed_rpm)
    old = program.segments[fastest].speed_rpm
    segments = list(program.segments)
    segments[fastest] = replace(segments[fastest], speed_rpm=spin_rpm)
    changed = {fastest}
    for i, seg in enumerate(segments):
        if seg.kind == "ramp" and seg.to_rpm == old:
            segments[i] = replace(seg, to_rpm=spin_rpm)
            changed.add(i)
    return Program(name=f"{program.name}@{spin_rpm:g}", segments=tuple(segments)), changed


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and resolve a scenario file."""
    path = Path(path)
    raw = read_toml(path, what="scenario")
    scenario = scenario_from_dict(raw, where=str(path), base_dir=path.parent)
    scenario.path = path
    return scenario
