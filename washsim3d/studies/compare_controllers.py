"""Every controller through the same spin program, on the 3D machine and on its SDOF twin.

The controllers are built by washsim3d.control.design (the control layer); this module is
the study only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from washsim3d import sdof
from washsim3d.analysis import sections, signals
from washsim3d.control import controllers as ctl
from washsim3d.control.design import ACTIVE_DT, design_schedule, make_controller
from washsim3d.control.registry import CONTROLLERS, KINDS
from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.inputs.programs import Program, Segment
from washsim3d.machine.dampers import mr_parameter_set
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import check_value, field_meta, override
from washsim3d.sim import twin
from washsim3d.sim.simulation import Simulation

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
COMPARED = tuple(n for n in CONTROLLERS if not KINDS[n].supervises)
"""The damper and active laws (a supervisor rewrites the program: not comparable on a fixed one)."""


def _machine_for(name: str, params: MachineParams) -> MachineParams:
    kind = KINDS[name]
    if kind.active:
        return override(params, {"physics.timestep": ACTIVE_DT, "physics.friction_timeconst": 0.002})
    if kind.passive:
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
    f_ver, _ = signals.transmitted_forces(t)
    peak_f_ver, peak_f_hor = sections.force_peaks(t)  # at every physics step, as in summary.json
    margin = signals.sliding_margin(t, machine)  # each foot's own mu, as in summary.json
    dissipated = np.trapezoid((t["damper_force_n"] * t["damper_velocity_m_s"]).sum(axis=1), time)
    tub_v = np.gradient(z, time)
    return {
        "peak_amplitude_m": float(np.abs(z[band]).max()) if band.any() else None,
        "steady_amplitude_m": float((z[spin].max() - z[spin].min()) / 2),
        "peak_f_ver_n": peak_f_ver,
        "spin_f_ver_n": float(f_ver[spin].max()),
        "peak_f_hor_n": peak_f_hor,
        "min_f_rsf_n": float(margin.min()),
        "walk_m": signals.walk_distance(t),
        "energy_j": float(dissipated),
        "actuator_power_w": float(np.mean(np.abs(t["active_force_n"] * tub_v))),
        "min_damper_power_w": float((t["damper_force_n"] * t["damper_velocity_m_s"]).min()),
        "volts_range": [float(t["command_volts"].min()), float(t["command_volts"].max())],
    }


def run_sdof(
    name: str, params: MachineParams, controller: ctl.Controller, program: Program
) -> dict[str, Any]:
    p = params.to_sdof()
    kind = KINDS[name]
    mr = mr_parameter_set(params.suspension.damper_mr_set) if kind.needs_mr else None
    damper = twin.TwinDamper.of_machine(params, mr)
    dt = ACTIVE_DT if kind.active else 2e-4

    end = program.duration_s * (1 - 1e-12)

    def speed(time: float) -> float:
        # an ideal drive follows the program; past its end it holds the last speed (the
        # reference there is None, and a jump to 0 would be a huge angular acceleration)
        ref = program.reference(min(time, end))
        return abs(ref) if ref is not None else 0.0

    t = twin.simulate_twin(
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
    f_rsf = np.asarray(sdof.sliding_margin(f_ver, p))  # eq. 2.14 on the twin's base force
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
    names: tuple[str, ...] = COMPARED,
    *,
    program: Program = SPIN_PROGRAM,
    models: tuple[str, ...] = ("3d", "sdof"),
    volts: float = 0.3,
    progress=None,
) -> list[dict[str, Any]]:  # noqa: ANN001
    """One row per (controller, model) with the keys of the issue."""
    schedule = design_schedule(params) if any(KINDS[n].cls is ctl.ScheduledMR for n in names) else None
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


def check_choices(
    *, controllers: str | None, models: str, volts: float
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The ``compare-controllers`` options: (controller kinds, models); InputError names the option."""
    names = tuple(controllers.split(",")) if controllers is not None else COMPARED
    for name in names:
        if name not in COMPARED:
            raise InputError("--controllers", name, "comma-separated names from " + ", ".join(COMPARED))
    chosen = tuple(models.split(","))
    for model in chosen:
        if model not in ("3d", "sdof"):
            raise InputError("--models", model, "3d, sdof or both")
    try:
        # mr_constant's own gain: its declared range (ConstantVoltage.volts)
        check_value("--mr-constant-volts", volts, field_meta(ctl.ConstantVoltage, "volts"))
    except InputError as err:
        raise InputError(err.field, err.value, f"{err.allowed} (for mr_constant)") from None
    return names, chosen


def table(rows: list[dict[str, Any]]) -> list[str]:
    """The lines ``washsim3d compare-controllers`` prints (mm, N, J; a diverged row's cause)."""
    lines = [
        f"{'controller':<22} {'model':<5} {'peak X [mm]':>11} {'spin X [mm]':>11} {'F_ver [N]':>9} "
        f"{'F_hor [N]':>9} {'min F_rsf':>9} {'walk [mm]':>9} {'E [J]':>8}"
    ]
    for r in rows:
        if r["status"] != "ok":
            lines.append(
                f"{r['controller']:<22} {r['model']:<5} diverged at {r['time_s']:.2f} s: {r['cause']}"
            )
            continue
        walk = "-" if r["walk_m"] is None else f"{r['walk_m'] * 1e3:9.2f}"
        lines.append(
            f"{r['controller']:<22} {r['model']:<5} {r['peak_amplitude_m'] * 1e3:11.2f} "
            f"{r['steady_amplitude_m'] * 1e3:11.2f} {r['peak_f_ver_n']:9.1f} {r['peak_f_hor_n']:9.1f} "
            f"{r['min_f_rsf_n']:9.1f} {walk:>9} {r['energy_j']:8.0f}"
        )
    return lines
