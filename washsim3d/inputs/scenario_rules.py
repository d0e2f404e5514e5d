"""The cross-field rules of a scenario (washsim3d.inputs.scenario), checked before any simulation.

The sample and control periods are whole multiples of the physics step, an active loop's
step is short enough, semi-active laws have an MR damper, the unbalance and laundry lie
inside the drum, and every program speed is within the drive's reach
(:class:`washsim3d.machine.drive.DriveReach`). Each failure is one
:class:`~washsim3d.errors.InputError` naming the key a user writes.
"""

from __future__ import annotations

from typing import Any

from washsim3d.control import active
from washsim3d.control import controllers as ctl
from washsim3d.control.design import ControllerSpec
from washsim3d.control.registry import ACTIVE, KINDS
from washsim3d.errors import InputError
from washsim3d.inputs.programs import Program
from washsim3d.inputs.scenario_schema import SCENARIO_KEYS, ScenarioFile
from washsim3d.machine.drive import MAX_SPEED_RPM, DriveReach
from washsim3d.machine.model import check_buildable
from washsim3d.machine.params import MachineParams

SEMI_ACTIVE_DAMPERS = ("mr", "bingham")
"""The dampers (suspension.damper_kind) a semi-active law can command."""


def _param_key(data: ScenarioFile, path: str) -> str:
    """The key a user writes for machine parameter ``path``."""
    if path in SCENARIO_KEYS:
        return SCENARIO_KEYS[path]
    return f"machine.set.{path}"


def _multiple(value: float, step: float) -> bool:
    ratio = value / step
    return ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) <= 1e-6 * ratio


def check_rules(
    data: ScenarioFile, params: MachineParams, program: Program, replaced: set[int], *, where: str
) -> ControllerSpec:
    """Check the cross-field rules of a scenario (its program already resolved, ``replaced``
    the indices of the segments ``program.spin_rpm`` changed); the controller resolved
    (an ``mr_scheduled`` table designed) and built once on these values."""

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
    bearing = drum.bearing_damping + drum.bearing_damping_per_kg * load.bearing_mass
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
    # --- backstops: the model builds (one compile, no settling) and the controller builds
    try:
        check_buildable(params)
    except InputError as err:
        fail(_param_key(data, err.field), err.value, err.allowed)
    section = data.controller
    gains, ctrl_dt = section.gains(), getattr(section, "ctrl_dt_s", None)
    try:
        spec = ControllerSpec.resolve(section.kind, params, gains=gains, ctrl_dt=ctrl_dt)
        spec.build(params)
    except InputError as err:
        fail(f"controller.{err.field.rpartition('.')[2]}", err.value, err.allowed)
    except (ArithmeticError, ValueError) as err:  # a gain set the design cannot solve
        fail("controller", gains, f"gains {section.kind} can be designed with ({err})")
    return spec


def _check_drive(
    data: ScenarioFile, params: MachineParams, program: Program, replaced: set[int], fail: Any
) -> None:
    reach = DriveReach.of(params)
    if params.load.laundry and reach.lift_torque >= reach.torque_max:
        fail(
            "load.laundry_dry_kg",
            params.load.laundry_dry_mass,
            f"a load the motor can lift wet, all on one side: m g r < K_T i_max = {reach.torque_max:g} N m, "
            f"here {reach.lift_torque:.3g} N m ({params.load.wet_mass:.3g} kg wet)",
        )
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
    section = data.controller
    kind, info = section.kind, KINDS[section.kind]
    damper = params.suspension.damper_kind
    damper_key = "machine.set.suspension.damper_kind"
    if info.needs_mr and damper not in SEMI_ACTIVE_DAMPERS:
        fail(
            "controller.kind",
            kind,
            f"passive or an active law ({', '.join(ACTIVE)}): a semi-active {kind} needs "
            f"an MR damper, {damper_key} = 'mr' or 'bingham' (here {damper!r})",
        )
    if info.active and damper == "mr":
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
    if info.cls is ctl.SkyhookOnOff:
        high = section.v_high if section.v_high is not None else ctl.SkyhookOnOff.v_high
        if section.v_low is not None and section.v_low > high:
            fail("controller.v_low", section.v_low, f"<= controller.v_high = {high:g} V")
    scheduled = info.cls is ctl.ScheduledMR
    if scheduled and (section.speeds_rpm is None) != (section.volts is None):
        missing = "volts" if section.volts is None else "speeds_rpm"
        fail(f"controller.{missing}", None, "a list beside the other (the table: speeds_rpm and volts)")
    if scheduled and section.speeds_rpm is not None:
        speeds = section.speeds_rpm
        if len(speeds) != len(section.volts or []):
            fail(
                "controller.volts",
                section.volts,
                f"{len(speeds)} voltages, one per speed in controller.speeds_rpm",
            )
        if any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
            fail("controller.speeds_rpm", speeds, "increasing speeds")
    if info.active:
        period = ctrl_dt if ctrl_dt is not None else info.default_ctrl_dt
        if not _multiple(period, step):
            fail(
                "physics.timestep_s",
                step,
                f"a step that divides the {kind} control period controller.ctrl_dt_s = {period:g} s"
                + (" (its default)" if ctrl_dt is None else "")
                + f", e.g. physics.timestep_s = {period:g}",
            )
        on = section.speed_on_rpm if section.speed_on_rpm is not None else info.cls.speed_on_rpm
        off = section.speed_off_rpm if section.speed_off_rpm is not None else info.cls.speed_off_rpm
        if not off > on:
            fail(
                "controller.speed_off_rpm", off, f"> controller.speed_on_rpm = {on:g} rpm (the active window)"
            )
        slowest = 60.0 / ((active.Repetitive.MAX_DELAY_SAMPLES - 2) * period)
        if info.cls is active.Repetitive and not on >= slowest:
            fail(
                "controller.speed_on_rpm",
                on,
                f">= {slowest:.3g} rpm: the delay line holds one revolution at it, at most "
                f"{active.Repetitive.MAX_DELAY_SAMPLES} control steps of {period:g} s",
            )
        # absent gains: the class's defaults (the dataclass fields' defaults)
        gain = section.gain if section.gain is not None else info.cls.gain
        tau = section.tau if section.tau is not None else info.cls.tau
        # the baseline's machine, without the unbalance (a laundry baseline keeps its wet mass)
        lighter = params.load.carried_mass - params.load.without_unbalance().carried_mass
        mass = params.suspended_mass - (lighter if data.run.baseline else 0.0)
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


def _segment_key(data: ScenarioFile, index: int, key: str) -> str:
    where = f" (in {data.program.file})" if data.program.file is not None else ""
    return f"program.segment[{index}].{key}{where}"
