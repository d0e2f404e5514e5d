"""Summary sections of a run: walk and vibration metrics measured directly on the 3D machine.

Walk is the cabinet's own motion on the floor (planar displacement, yaw, per-foot slip);
the forces into the cabinet are those of the springs, dampers and bellows; the resistive
sliding margin is measured at the feet (sum of mu_i N_i minus the net floor friction
force). Beside each, the SDOF twin's prediction (thesis eq. 2.14).

The signal primitives these sections read are in :mod:`washsim3d.analysis.signals`, the
windows and 1x fits in :mod:`washsim3d.analysis.windows`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from washsim3d import sdof
from washsim3d.analysis.signals import (
    LOADED_N,
    SLIDE_RANGE_M,
    SLIDE_WINDOW_S,
    _onset,
    _rolling_range,
    floor_friction,
    lift_off_classes,
    normal_force_residual,
    planar_distance,
    sliding_margin,
    slip_onsets,
    transmitted_forces,
    walk_distance,
)
from washsim3d.analysis.windows import force_ratio_by_speed, harmonic_windows, spin_force_metrics
from washsim3d.inputs.programs import Program
from washsim3d.machine import names
from washsim3d.machine.geometry import tub_clearance
from washsim3d.machine.params import MachineParams
from washsim3d.trajectory import Trajectory
from washsim3d.units import RPM


def lift_off_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Time in each lift-off class (:func:`lift_off_classes`), s; ``lift_off_s`` is
    hop_s + rocking_s (any foot off); the residual's rms and largest magnitude, N."""
    time = trajectory["time"]
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    classes = lift_off_classes(trajectory, params)
    residual = normal_force_residual(trajectory, params)
    out = {f"{name}_s": float(np.sum(mask) * dt) for name, mask in classes.items()}
    out["lift_off_s"] = out["hop_s"] + out["rocking_s"]
    out["normal_force_residual_rms_n"] = float(np.sqrt(np.mean(residual**2))) if len(residual) else 0.0
    out["max_normal_force_residual_n"] = float(np.max(np.abs(residual))) if len(residual) else 0.0
    return out


def events(trajectory: Trajectory, params: MachineParams) -> list[dict[str, Any]]:
    """The run's event onsets in time order, each {time_s, program_rpm, speed_rpm, event}:
    first slide, first yaw and translational slip, the first rocking, hop and chatter sample."""
    classes = lift_off_classes(trajectory, params)
    walk = walk_metrics(trajectory)
    masks: dict[str, np.ndarray] = {f"first {name}": mask for name, mask in classes.items()}
    found = []
    if walk["first_slide_s"] is not None:
        masks["first slide"] = trajectory["time"] >= walk["first_slide_s"]
    onsets = slip_onsets(trajectory)
    for kind in ("yaw", "translational"):
        if onsets[f"first_{kind}_slip_s"] is not None:
            masks[f"first {kind} slip"] = trajectory["time"] >= onsets[f"first_{kind}_slip_s"]
    for name, mask in masks.items():
        onset = _onset(mask, trajectory, "x")
        if onset["x_s"] is not None:
            found.append(
                {
                    "time_s": onset["x_s"],
                    "program_rpm": onset["x_program_rpm"],
                    "speed_rpm": onset["x_rpm"],
                    "event": name,
                }
            )
    return sorted(found, key=lambda e: e["time_s"])


def walk_metrics(trajectory: Trajectory) -> dict[str, Any]:
    """The cabinet's walk: displacement, yaw, path, per-foot slip, lift-off, first slide."""
    time = trajectory["time"]
    dt = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    xy = trajectory["cabinet_position_m"][:, :2]
    yaw = np.unwrap(trajectory["cabinet_yaw_rad"])
    feet = trajectory["foot_pos_m"]
    normal = trajectory["foot_force_n"][:, :, 2]
    loaded = normal > LOADED_N
    slip = []
    for i in range(len(names.FEET)):
        steps = np.linalg.norm(np.diff(feet[:, i, :2], axis=0), axis=1)
        slip.append(float(np.sum(steps * (loaded[1:, i] & loaded[:-1, i]))))
    window = max(1, int(round(SLIDE_WINDOW_S / dt))) if dt else 1
    sliding = np.zeros(len(time), dtype=bool)
    for i in range(len(names.FEET)):
        spans = np.maximum(_rolling_range(feet[:, i, 0], window), _rolling_range(feet[:, i, 1], window))
        sliding |= spans > SLIDE_RANGE_M
    first = int(np.argmax(sliding)) if sliding.any() else None
    off = ~loaded.all(axis=1)
    return {
        "walk_m": walk_distance(trajectory),
        "walk_path_m": float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))),
        "walk_yaw_rad": float(yaw[-1] - yaw[0]),
        "max_walk_yaw_rad": float(np.max(np.abs(yaw - yaw[0]))),
        "foot_slip_m": dict(zip(names.FEET, slip, strict=True)),
        "foot_min_normal_n": dict(zip(names.FEET, normal.min(axis=0).tolist(), strict=True)),
        "foot_max_normal_n": dict(zip(names.FEET, foot_normal_peaks(trajectory).tolist(), strict=True)),
        "lift_off_s": float(np.sum(off) * dt),
        "first_lift_off_s": float(time[np.argmax(off)]) if off.any() else None,
        "first_slide_s": float(time[first]) if first is not None else None,
        "first_slide_rpm": float(abs(trajectory["drum_speed_rpm"][first])) if first is not None else None,
        "first_slide_program_rpm": (
            float(abs(trajectory["reference_rpm"][first])) if first is not None else None
        ),
        "sliding_s": float(np.sum(sliding) * dt),
    }


def _peak(trajectory: Trajectory, sampled: np.ndarray, tracked: str) -> float:
    """The largest of a force's samples and, where the run tracked it at every physics step
    (signal ``tracked``), of its peaks between samples, N."""
    peak = float(sampled.max())
    if tracked in trajectory.signals:
        peak = max(peak, float(np.max(trajectory[tracked])))
    return peak


def foot_normal_peaks(trajectory: Trajectory) -> np.ndarray:
    """Each foot's largest normal force (order names.FEET), (4,) N: of the samples and,
    where the run tracked them (``foot_normal_peak_n``), of every physics step."""
    peaks = trajectory["foot_force_n"][:, :, 2].max(axis=0)
    if "foot_normal_peak_n" in trajectory.signals:
        peaks = np.maximum(peaks, trajectory["foot_normal_peak_n"].max(axis=0))
    return peaks


def force_peaks(trajectory: Trajectory) -> tuple[float, float]:
    """The largest dynamic vertical and horizontal force of the suspension into the cabinet
    (:func:`transmitted_forces`), over every physics step where the run tracked them, N."""
    f_ver, f_hor = transmitted_forces(trajectory)
    return _peak(trajectory, f_ver, "f_ver_peak_n"), _peak(trajectory, f_hor, "f_hor_peak_n")


def force_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Forces into the cabinet (dynamic vertical, horizontal: each its own maximum, at
    whatever speed, over every physics step where the run tracked them (else of the
    samples, within cos(pi / samples a revolution) of the peak), and of the 1x amplitudes
    per revolution window), the floor friction the feet carry, the measured sliding margin,
    the spin plateau's same-instant ratio (:func:`spin_force_metrics`) and the ratio per
    speed (:func:`force_ratio_by_speed`)."""
    max_f_ver, max_f_hor = force_peaks(trajectory)
    margin = sliding_margin(trajectory, params)
    h = harmonic_windows(trajectory)
    return {
        "max_f_ver_n": max_f_ver,
        "max_f_hor_n": max_f_hor,
        "max_f_ver_1x_n": float(np.nanmax(h["f_ver"])) if len(h["f_ver"]) else None,
        "max_f_hor_1x_n": float(np.nanmax(h["f_hor"])) if len(h["f_hor"]) else None,
        "max_floor_friction_n": _peak(trajectory, floor_friction(trajectory), "floor_friction_peak_n"),
        "min_f_rsf_measured_n": float(margin.min()),
        **spin_force_metrics(trajectory),
        "force_ratio_by_speed": force_ratio_by_speed(trajectory),
    }


STRIKE_FORCE_N = 20.0
"""N: a pad pushing harder than this is striking its wall. A free pad's own inertia under
the tub's largest accelerations (0.1 kg x about 50 m/s^2) stays below 5 N."""
STRIKES_LISTED = 50
"""summary.json lists at most this many strikes (the hardest ones, in time order)."""


def strikes(trajectory: Trajectory, params: MachineParams) -> list[dict[str, Any]]:
    """Every strike of the tub on a wall, in time order: a run of samples in which a pad
    facing that wall pushes more than STRIKE_FORCE_N. Each with its time (the sample of
    its peak, s), program and drum speed (rpm), wall, the pad pushing hardest, peak force (N, the wall's pads
    together at their sample peaks), impulse (N s, over the strike and the sample either
    side), deepest pad deflection (m) and penetration (m: how far the tub's outline went
    beyond the wall's inner face, 0 if never)."""
    if "bumper_force_n" not in trajectory.signals:
        return []
    force = trajectory["bumper_force_n"]
    impulse = trajectory["bumper_impulse_ns"]
    deflection = trajectory["bumper_deflection_m"]
    clearance = trajectory["wall_clearance_m"]
    time, n = trajectory["time"], len(trajectory["time"])
    out = []
    for w, wall in enumerate(names.WALLS):
        cols = [i for i, b in enumerate(names.BUMPERS) if names.bumper_wall(b) == wall]
        wall_force = force[:, cols].sum(axis=1)
        hit = (force[:, cols] > STRIKE_FORCE_N).any(axis=1)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], hit.astype(int), [0]])))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            peak = start + int(np.argmax(wall_force[start:stop]))
            lo, hi = max(start - 1, 0), min(stop + 1, n)
            hardest = cols[int(np.argmax(force[peak, cols]))]
            out.append(
                {
                    "time_s": float(time[peak]),
                    "program_rpm": float(trajectory["reference_rpm"][peak]),
                    "speed_rpm": float(abs(trajectory["drum_speed_rpm"][peak])),
                    "wall": wall,
                    "bumper": names.BUMPERS[hardest],
                    "peak_force_n": float(wall_force[peak]),
                    "impulse_ns": float(impulse[lo:hi, cols].sum()),
                    "deflection_m": float(deflection[start:stop, cols].max()),
                    "penetration_m": float(max(0.0, -clearance[start:stop, w].min())),
                    "duration_s": float(time[min(stop, n - 1)] - time[max(start - 1, 0)]),
                }
            )
    return sorted(out, key=lambda strike: strike["time_s"])


def max_tub_amplitude(trajectory: Trajectory) -> float:
    """The tub's largest amplitude hypot(y, z), m: of every physics step where the run
    tracked it between samples (``tub_peak_amplitude_m``), so it does not depend on the
    sample rate, and of the samples themselves."""
    disp = trajectory["tub_displacement_m"]
    sampled = float(np.max(np.hypot(disp[:, 1], disp[:, 2])))
    if "tub_peak_amplitude_m" in trajectory.signals:
        return max(sampled, float(np.max(trajectory["tub_peak_amplitude_m"])))
    return sampled


def vibration_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Tub amplitude, clearance to the walls' inner faces, and the strikes (:func:`strikes`):
    the STRIKES_LISTED hardest in time order, their count, the largest force and impulse."""
    disp = trajectory["tub_displacement_m"]
    clearance = tub_clearance(trajectory, params)
    found = strikes(trajectory, params)
    hardest = sorted(found, key=lambda strike: -strike["peak_force_n"])[:STRIKES_LISTED]
    return {
        "max_tub_amplitude_m": max_tub_amplitude(trajectory),
        "max_tub_displacement_m": dict(zip(("x", "y", "z"), np.abs(disp).max(axis=0).tolist(), strict=True)),
        "min_clearance_m": float(clearance.min()),
        "strike_count": len(found),
        "strikes": sorted(hardest, key=lambda strike: strike["time_s"]),
        "max_strike_force_n": max((x["peak_force_n"] for x in found), default=0.0),
        "max_strike_impulse_ns": max((x["impulse_ns"] for x in found), default=0.0),
    }


def by_segment(trajectory: Trajectory, program: Program, *, strike_times: Any = ()) -> list[dict[str, Any]]:
    """Walk per program segment: where (which segment, which speeds) the cabinet moved, its
    net walk and path, its yaw, the strikes in it (``strike_times``, s: :func:`strikes`) and
    the peak dynamic vertical force into the cabinet."""
    time, xy = trajectory["time"], trajectory["cabinet_position_m"][:, :2]
    speed = np.abs(trajectory["drum_speed_rpm"])
    yaw = np.unwrap(trajectory["cabinet_yaw_rad"])
    f_ver = transmitted_forces(trajectory)[0] if "suspension_force_n" in trajectory.signals else None
    strike_times = np.asarray(strike_times, dtype=float)
    rows, start = [], 0.0
    for index, seg in enumerate(program.segments):
        end = start + seg.duration_s
        inside = (time >= start) & (time <= end)
        if inside.sum() >= 2:
            part = xy[inside]
            steps = np.linalg.norm(np.diff(part, axis=0), axis=1)
            rate = steps / np.diff(time[inside])
            rows.append(
                {
                    "segment": index,
                    "kind": seg.kind,
                    "start_s": start,
                    "end_s": end,
                    "speed_rpm_min": float(speed[inside].min()),
                    "speed_rpm_max": float(speed[inside].max()),
                    "walk_m": planar_distance(part),
                    "path_m": float(steps.sum()),
                    "yaw_rad": float(yaw[inside][-1] - yaw[inside][0]),
                    # a strike at a boundary sample counts in the segment it starts
                    "strikes": int(((strike_times >= start) & (strike_times < end)).sum()),
                    "max_f_ver_n": float(f_ver[inside].max()) if f_ver is not None else None,
                    "fastest_walk_rpm": float(speed[inside][1:][np.argmax(rate)]) if len(rate) else None,
                }
            )
        start = end
    return rows


def sdof_comparison(
    trajectory: Trajectory, params: MachineParams, *, bin_rpm: float = 50.0
) -> dict[str, Any]:
    """The SDOF twin's F_rsf(w) beside the measured margin, per speed bin, and the speed at
    which the SDOF first predicts sliding along this run's speed history: by eq. 2.14
    (static weight) and by the dynamic criterion (the vertical force modulating the normal
    force). The twin is :func:`washsim3d.sdof.steady_state` of the machine's reduction: the
    thesis's closed forms for viscous dampers, the describing function for friction ones
    (the dampers' Coulomb level counted), the same numbers ``washsim3d sdof --params`` gives.
    ``sdof_peak_amplitude_m`` is the twin's largest steady amplitude along the run's speeds
    (at ``sdof_peak_amplitude_rpm``): its resonance amplitude where the run passes it."""
    p = params.to_sdof(unbalance=spin_unbalance(trajectory, params))
    speed = np.abs(trajectory["drum_speed_rpm"])
    margin = sliding_margin(trajectory, params)
    twin = sdof.steady_state(speed * RPM, p)
    predicted = np.atleast_1d(twin.f_rsf_n)
    dynamic = np.atleast_1d(twin.f_rsf_dynamic_n)
    amplitude = np.atleast_1d(twin.amplitude_m)
    negative = np.flatnonzero(predicted < 0)
    negative_dynamic = np.flatnonzero(dynamic < 0)
    rows = []
    top = float(speed.max()) if len(speed) else 0.0
    for low in np.arange(0.0, top + bin_rpm, bin_rpm):
        inside = (speed >= low) & (speed < low + bin_rpm)
        if inside.any():
            centre = low + bin_rpm / 2
            at_centre = sdof.steady_state(centre * RPM, p)
            rows.append(
                {
                    "speed_rpm": float(centre),
                    "sdof_f_rsf_n": float(at_centre.f_rsf_n),
                    "sdof_f_rsf_dynamic_n": float(at_centre.f_rsf_dynamic_n),
                    "measured_min_f_rsf_n": float(margin[inside].min()),
                }
            )
    time = trajectory["time"]
    peak = int(np.argmax(amplitude)) if amplitude.size else None
    return {
        "sdof_first_slide_rpm": float(speed[negative[0]]) if negative.size else None,
        "sdof_first_slide_s": float(time[negative[0]]) if negative.size else None,
        "sdof_dynamic_first_slide_rpm": float(speed[negative_dynamic[0]]) if negative_dynamic.size else None,
        "sdof_dynamic_first_slide_s": float(time[negative_dynamic[0]]) if negative_dynamic.size else None,
        "sdof_peak_amplitude_m": float(amplitude[peak]) if peak is not None else None,
        "sdof_peak_amplitude_rpm": float(speed[peak]) if peak is not None else None,
        "f_rsf_by_speed": rows,
    }


TOP_SPEED_SHARE = 0.95
"""Samples at or above this share of a run's top speed are its spin (spin_unbalance)."""


def spin_unbalance(trajectory: Trajectory, params: MachineParams) -> float | None:
    """The unbalance the SDOF twin of a run takes, kg m: a point load's m_u (None: the
    parameters'), a laundry load's as measured in its spin (the median of ``unbalance_kg_m``
    over the samples at >= TOP_SPEED_SHARE of the run's top speed: where the load lies once
    it stays on the wall, which is what the spin shakes the machine with)."""
    if not params.load.laundry or "unbalance_kg_m" not in trajectory.signals:
        return None
    speed = np.abs(trajectory["drum_speed_rpm"])
    if not len(speed):
        return 0.0
    top = speed >= TOP_SPEED_SHARE * speed.max()
    return float(np.median(trajectory["unbalance_kg_m"][top]))


def unbalance_metrics(
    trajectory: Trajectory, params: MachineParams, decision: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The measured unbalance (Washer.unbalance, every sample): at the end, in the spin
    (spin_unbalance; a point load's constant m_u), its largest, and with a supervisor's
    ``decision`` the measured value at the moment of its estimate (``measured_at_estimate``),
    beside ``estimated_unbalance_kg_m``, so an estimator is judged against what the drum
    carried then."""
    if "unbalance_kg_m" not in trajectory.signals or not len(trajectory["time"]):
        return {}
    u, axial, time = trajectory["unbalance_kg_m"], trajectory["unbalance_axial_m"], trajectory["time"]
    spin = spin_unbalance(trajectory, params)
    out: dict[str, Any] = {
        "load_model": params.load.model,
        "unbalance_end_kg_m": float(u[-1]),
        "unbalance_end_axial_m": float(axial[-1]),
        "unbalance_spin_kg_m": float(u[-1]) if spin is None else spin,
        "unbalance_max_kg_m": float(u.max()),
    }
    if decision is not None and decision.get("time_s") is not None:
        k = int(np.clip(np.searchsorted(time, decision["time_s"]), 0, len(time) - 1))
        out["unbalance_at_estimate_kg_m"] = float(u[k])
        out["unbalance_at_estimate_axial_m"] = float(axial[k])
        # a redistributing supervisor's every estimate, beside what the drum carried then
        out["estimates"] = []
        for attempt in decision.get("attempts", []):
            k = int(np.clip(np.searchsorted(time, attempt["time_s"]), 0, len(time) - 1))
            out["estimates"].append(
                {
                    "time_s": attempt["time_s"],
                    "action": attempt["action"],
                    "estimated_kg_m": attempt["estimated_unbalance_kg_m"],
                    "measured_kg_m": float(u[k]),
                    "measured_axial_m": float(axial[k]),
                }
            )
    return {"unbalance": out}


def explain(summary: dict[str, Any]) -> str:
    """Words for where the 3D machine and the SDOF prediction part ways."""
    first, predicted = summary.get("first_slide_rpm"), summary.get("sdof_first_slide_rpm")
    reasons = []
    ratio = summary.get("f_hor_over_f_ver_spin")
    if ratio is not None and abs(ratio - 0.25) > 0.05:
        reasons.append(
            f"at the spin the horizontal force is {ratio:.2f} of the vertical (the thesis assumes 0.25)"
        )
    if summary.get("rocking_s", 0) > 0:
        reasons.append(f"one side of the feet unloads for {summary['rocking_s']:.2f} s (rocking)")
    if summary.get("hop_s", 0) > 0:
        reasons.append(f"all four feet are off for {summary['hop_s']:.2f} s")
    if abs(summary.get("max_walk_yaw_rad", 0.0)) > 0.01:
        reasons.append(f"the cabinet yaws up to {summary['max_walk_yaw_rad']:.3f} rad")
    dynamic = summary.get("sdof_dynamic_first_slide_rpm")
    if dynamic is not None:
        reasons.append(f"with the normal force modulated the SDOF twin slides from {dynamic:.0f} rpm")
    if first is None and predicted is None:
        head = "neither the 3D machine nor the SDOF twin (eq. 2.14) slides"
    elif first is None:
        head = f"the SDOF twin predicts sliding from {predicted:.0f} rpm; the 3D machine does not slide"
    elif predicted is None:
        head = f"the 3D machine slides from {first:.0f} rpm; the SDOF twin (eq. 2.14) predicts no sliding"
    else:
        head = f"the 3D machine slides from {first:.0f} rpm, the SDOF twin predicts {predicted:.0f} rpm"
    return head + ("; " + "; ".join(reasons) if reasons else "")


def energy_metrics(trajectory: Trajectory, params: MachineParams) -> dict[str, Any]:
    """Energy of the actuators and the dampers over the run, from the samples (trapezoid):

    - ``actuator_energy_j``: the actuators' absolute mechanical work, the integral of
      sum_i |F_i v_i| (F_i = active_force / (2 cos lean), each damper's share along it;
      v_i its stroke velocity): what an actuator without energy recovery must handle;
    - ``actuator_power_w``: that work over the run's duration (mean |F v|, W);
    - ``actuator_net_energy_j``: the signed work sum_i F_i v_i (> 0: energy put in);
    - ``damper_energy_j``: the energy the dampers dissipate, the integral of their
      resistance (``damper_force_n``, the active share excluded) times their velocity.

    A sampled estimate: exact for forces that change slowly over ``sample_dt``; at
    sample_dt 10 ms the active window's frequencies (<= 5 Hz, 300 rpm) have >= 20 samples
    a cycle."""
    time = trajectory["time"]
    velocity = trajectory["damper_velocity_m_s"]
    share = trajectory["active_force_n"] / (2.0 * params.suspension.damper_vertical_cosine)
    actuator = share[:, None] * velocity
    dissipated = (trajectory["damper_force_n"] * velocity).sum(axis=1)
    duration = float(time[-1] - time[0]) if len(time) > 1 else 0.0
    absolute = float(np.trapezoid(np.abs(actuator).sum(axis=1), time)) if duration else 0.0
    return {
        "actuator_energy_j": absolute,
        "actuator_power_w": absolute / duration if duration else 0.0,
        "actuator_net_energy_j": float(np.trapezoid(actuator.sum(axis=1), time)) if duration else 0.0,
        "damper_energy_j": float(np.trapezoid(dissipated, time)) if duration else 0.0,
    }
