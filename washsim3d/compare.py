"""Every controller through the same spin program, on the 3D machine and on its SDOF twin."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import replace
from typing import Any

import numpy as np

from washsim3d import controllers as ctl
from washsim3d import metrics, sdof, twin
from washsim3d.elements import mr_loop, mr_parameter_set
from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.params import MachineParams, override
from washsim3d.programs import Program, Segment
from washsim3d.simulation import Simulation

ACTIVE_DT = 5e-5
"""s: the step of runs with an active controller: the filtered acceleration loop needs
dt < 2 tau / (1 + K/M) = 0.105 ms (K = 170, M = 61 kg, tau = 0.2 ms)."""

SPIN_PROGRAM = Program(
    "compare_spin",
    (
        Segment(kind="ramp", to_rpm=100.0, duration_s=3.0),
        Segment(kind="hold", speed_rpm=100.0, duration_s=2.0),
        Segment(kind="ramp", to_rpm=1000.0, duration_s=15.0),
        Segment(kind="hold", speed_rpm=1000.0, duration_s=4.0),
    ),
)
RESONANCE_BAND_RPM = (100.0, 400.0)
FIXED_VOLTS = (0.0, 0.75, 1.5, 2.25)


def mr_equivalent_damping(params: MachineParams, omega: float, stroke: float, volts: float) -> float:
    """Vertical equivalent viscous damping of the machine's two MR dampers (plus the bellows)
    at one speed, stroke amplitude and voltage: E per cycle / (pi w X^2) of the steady loop."""
    mr = mr_parameter_set(params.suspension.damper_mr_set)
    lean = math.cos(params.suspension.damper_angle)
    bellows = 2.0 * params.suspension.bellows_damping * math.cos(params.suspension.bellows_angle) ** 2
    freq = omega / (2 * math.pi)
    loop = mr_loop(mr, volts=volts, freq_hz=freq, amplitude_m=stroke, cycles=3, dt=min(2e-4, 0.02 / freq))
    return 2 * lean**2 * loop.energy_per_cycle(freq) / (math.pi * omega * stroke**2) + bellows


def design_schedule(
    params: MachineParams,
    *,
    speeds_rpm: np.ndarray | None = None,
    margin_n: float = 50.0,
    volts_grid: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The speed-scheduled MR look-up table (thesis ch. 6), computed off-line on the SDOF twin.

    At each speed, the voltage minimising amplitude / passive amplitude + transmitted force /
    passive force (eqs. 2.5, 2.9) subject to F_rsf >= 50 N (eq. 2.14, the Tuerkay &
    Taspinar margin) among the voltages; each voltage's damping is the equivalent viscous
    damping of the MR pair at the amplitude it gives (one fixed-point pass from the
    passive amplitude). Below sqrt(2) w_n damping lowers both terms, so the table is high
    through resonance; above, it lowers force only when taken away, so the table falls.
    """
    speeds = np.asarray(
        speeds_rpm
        if speeds_rpm is not None
        else [60, 100, 130, 155, 180, 220, 260, 300, 400, 600, 1000, 1400],
        dtype=float,
    )
    grid = np.asarray(volts_grid if volts_grid is not None else np.linspace(0.0, 2.25, 10))
    p = params.to_sdof()
    lean = math.cos(params.suspension.damper_angle)
    table = []
    for rpm in speeds:
        w = rpm * sdof.RPM
        x_passive, f_passive = float(sdof.amplitude(w, p)), float(sdof.vertical_force(w, p))
        best, best_cost = 0.0, math.inf
        for v in grid:
            c = mr_equivalent_damping(params, w, max(x_passive * lean, 1e-4), float(v))
            x = float(sdof.amplitude(w, replace(p, damping=c)))
            c = mr_equivalent_damping(params, w, max(x * lean, 1e-4), float(v))
            q = replace(p, damping=c)
            if float(sdof.resistive_sliding_force(w, q)) < margin_n:
                continue
            cost = float(sdof.amplitude(w, q)) / x_passive + float(sdof.vertical_force(w, q)) / f_passive
            if cost < best_cost:
                best, best_cost = float(v), cost
        table.append(best)
    return speeds, np.array(table)


_GAIN_CLASSES: dict[str, type[ctl.Controller]] = {
    "skyhook_on_off": ctl.SkyhookOnOff,
    "skyhook_continuous": ctl.SkyhookContinuous,
    "groundhook": ctl.Groundhook,
    "lyapunov": ctl.Lyapunov,
    "bang_bang": ctl.DecentralizedBangBang,
    "clipped_optimal": ctl.ClippedOptimal,
    "acceleration_feedback": ctl.AccelerationFeedback,
    "repetitive": ctl.Repetitive,
}
ACTIVE = ("acceleration_feedback", "repetitive")
"""The controllers that apply an active force (the rest command the MR damper voltage)."""


def controller_gains(name: str) -> tuple[str, ...]:
    """The gains a controller kind takes (its dataclass fields, less its name, SDOF design and
    control period); ``mr_constant`` takes ``volts``, ``mr_scheduled`` its table."""
    if name == "passive":
        return ()
    if name == "mr_constant":
        return ("volts",)
    if name == "mr_scheduled":
        return ("speeds_rpm", "volts")
    if name not in _GAIN_CLASSES:
        raise InputError("controller", name, "one of " + ", ".join(ctl.CONTROLLERS))
    return tuple(
        f.name for f in dataclasses.fields(_GAIN_CLASSES[name]) if f.name not in ("name", "sdof", "ctrl_dt")
    )


def make_controller(
    name: str,
    params: MachineParams,
    *,
    volts: float = 0.0,
    schedule: tuple[np.ndarray, np.ndarray] | None = None,
    gains: dict[str, Any] | None = None,
    ctrl_dt: float | None = None,
) -> ctl.Controller:
    """A controller by name, designed on the machine's SDOF reduction (``params.to_sdof()``).

    ``gains`` replace the defaults of the kind's gains (:func:`controller_gains`); ``ctrl_dt``
    (s) is the control period: active laws default to :data:`ACTIVE_DT`, the others to
    every physics step. ``mr_scheduled`` without ``schedule`` designs its table
    (:func:`design_schedule`, some seconds).
    """
    if name not in ctl.CONTROLLERS:
        raise InputError("controller", name, "one of " + ", ".join(ctl.CONTROLLERS))
    gains = dict(gains or {})
    allowed = controller_gains(name)
    for key in sorted(gains):
        if key not in allowed:
            raise InputError(
                f"{name}.{key}",
                gains[key],
                f"a gain of {name}: " + (", ".join(allowed) if allowed else "it has none"),
            )
    if name == "passive":
        if ctrl_dt is not None:
            raise InputError("passive.ctrl_dt", ctrl_dt, "no control period: a passive suspension has none")
        return ctl.Passive()
    controller: ctl.Controller
    if name == "mr_constant":
        controller = ctl.ConstantVoltage(volts=gains.get("volts", volts))
    elif name == "mr_scheduled":
        if "speeds_rpm" in gains or "volts" in gains:
            schedule = (np.asarray(gains.get("speeds_rpm", [])), np.asarray(gains.get("volts", [])))
        speeds, table = schedule if schedule is not None else design_schedule(params)
        controller = ctl.ScheduledMR(speeds_rpm=speeds, volts=table)
    else:
        cls = _GAIN_CLASSES[name]
        fields = {f.name for f in dataclasses.fields(cls)}
        kwargs: dict[str, Any] = dict(gains)
        if "sdof" in fields:
            kwargs["sdof"] = params.to_sdof()
        if name in ACTIVE:
            kwargs["ctrl_dt"] = ACTIVE_DT if ctrl_dt is None else ctrl_dt
        controller = cls(**kwargs)
    if ctrl_dt is not None and name not in ACTIVE:
        controller.ctrl_dt = ctrl_dt  # semi-active laws: a class attribute (None: every step)
    return controller


def _machine_for(name: str, params: MachineParams) -> MachineParams:
    if name in ("acceleration_feedback", "repetitive"):
        return override(params, {"physics.timestep": ACTIVE_DT, "physics.friction_timeconst": 0.002})
    if name == "passive":
        return params
    return override(params, {"suspension.damper_kind": "mr"})


def run_3d(name: str, params: MachineParams, controller: ctl.Controller, program: Program) -> dict[str, Any]:
    machine = _machine_for(name, params)
    sim = Simulation(machine, program=program, controller=controller, sample_dt=1e-3)
    t = sim.run()
    time, speed = t["time"], np.abs(t["drum_speed_rpm"])
    z = t["tub_displacement_m"][:, 2]
    band = (speed >= RESONANCE_BAND_RPM[0]) & (speed <= RESONANCE_BAND_RPM[1])
    spin = time >= time[-1] - 2.0
    f_ver, f_hor = metrics.transmitted_forces(t)
    margin = metrics.sliding_margin(t, machine)  # each foot's own mu, as in summary.json
    dissipated = np.trapezoid((t["damper_force_n"] * t["damper_velocity_m_s"]).sum(axis=1), time)
    tub_v = np.gradient(z, time)
    return {
        "peak_amplitude_m": float(np.abs(z[band]).max()) if band.any() else None,
        "steady_amplitude_m": float((z[spin].max() - z[spin].min()) / 2),
        "peak_f_ver_n": float(f_ver.max()),
        "spin_f_ver_n": float(f_ver[spin].max()),
        "peak_f_hor_n": float(f_hor.max()),
        "min_f_rsf_n": float(margin.min()),
        "walk_m": metrics.walk_distance(t),
        "energy_j": float(dissipated),
        "actuator_power_w": float(np.mean(np.abs(t["active_force_n"] * tub_v))),
        "min_damper_power_w": float((t["damper_force_n"] * t["damper_velocity_m_s"]).min()),
        "volts_range": [float(t["command_volts"].min()), float(t["command_volts"].max())],
    }


def run_sdof(
    name: str, params: MachineParams, controller: ctl.Controller, program: Program
) -> dict[str, Any]:
    p = params.to_sdof()
    mr = (
        None
        if name in ("passive", "acceleration_feedback", "repetitive")
        else mr_parameter_set(params.suspension.damper_mr_set)
    )
    damper = twin.TwinDamper.of_machine(params, mr)
    dt = ACTIVE_DT if name in ("acceleration_feedback", "repetitive") else 2e-4

    end = program.duration_s * (1 - 1e-12)

    def speed(time: float) -> float:
        # an ideal drive follows the program; past its end it holds the last speed (the
        # reference there is None, and a jump to 0 would be a huge angular acceleration)
        ref = program.reference(min(time, end))
        return abs(ref) if ref is not None else 0.0

    t = twin.simulate(
        p,
        controller,
        speed_rpm=speed,
        duration=program.duration_s,
        damper=damper,
        dt=dt,
        sample_every=max(1, int(round(1e-3 / dt))),
    )
    band = (t.speed_rpm >= RESONANCE_BAND_RPM[0]) & (t.speed_rpm <= RESONANCE_BAND_RPM[1])
    spin = t.time >= t.time[-1] - 2.0
    f_ver = np.abs(t.base_force)
    f_rsf = p.friction * p.machine_mass * p.gravity - p.horizontal_ratio * f_ver
    return {
        "peak_amplitude_m": float(np.abs(t.displacement[band]).max()) if band.any() else None,
        "steady_amplitude_m": float((t.displacement[spin].max() - t.displacement[spin].min()) / 2),
        "peak_f_ver_n": float(f_ver.max()),
        "spin_f_ver_n": float(f_ver[spin].max()),
        "peak_f_hor_n": float(p.horizontal_ratio * f_ver.max()),
        "min_f_rsf_n": float(f_rsf.min()),
        "walk_m": None,
        "energy_j": float(np.trapezoid(t.damper_force * t.velocity, t.time)),
        "actuator_power_w": float(np.mean(np.abs(t.active_force * t.velocity))),
        "min_damper_power_w": float((t.damper_force * t.velocity).min()),
        "volts_range": [float(t.volts.min()), float(t.volts.max())],
    }


def compare_controllers(
    params: MachineParams,
    names: tuple[str, ...] = ctl.CONTROLLERS,
    *,
    program: Program = SPIN_PROGRAM,
    models: tuple[str, ...] = ("3d", "sdof"),
    volts: float = 0.3,
    progress=None,
) -> list[dict[str, Any]]:  # noqa: ANN001
    """One row per (controller, model) with the keys of the issue."""
    schedule = design_schedule(params) if "mr_scheduled" in names else None
    rows = []
    for name in names:
        for model in models:
            controller = make_controller(name, params, volts=volts, schedule=schedule)
            run = run_3d if model == "3d" else run_sdof
            try:
                row = {
                    "controller": name,
                    "model": model,
                    "status": "ok",
                    **run(name, params, controller, program),
                }
            except SimulationDiverged as err:  # reported as such, never as a result
                row = {
                    "controller": name,
                    "model": model,
                    "status": "diverged",
                    "time_s": err.time_s,
                    "cause": err.cause,
                    **dict.fromkeys(RESULT_KEYS),
                }
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


RESULT_KEYS = (
    "peak_amplitude_m",
    "steady_amplitude_m",
    "peak_f_ver_n",
    "spin_f_ver_n",
    "peak_f_hor_n",
    "min_f_rsf_n",
    "walk_m",
    "energy_j",
    "actuator_power_w",
    "min_damper_power_w",
    "volts_range",
)


def combined_objective(row: dict[str, Any], passive: dict[str, Any]) -> float:
    """Resonance amplitude and spin-speed transmitted force, each relative to passive."""
    return (
        row["peak_amplitude_m"] / passive["peak_amplitude_m"] + row["spin_f_ver_n"] / passive["spin_f_ver_n"]
    )
