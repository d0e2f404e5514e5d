"""The numbers of docs/topics/laundry.md (issue 24), each from one subcommand, run from the
repository root:

    .venv/bin/python docs/topics/laundry_measure.py angles
    .venv/bin/python docs/topics/laundry_measure.py held-vs-free [SCENARIO]
    .venv/bin/python docs/topics/laundry_measure.py cost
    .venv/bin/python docs/topics/laundry_measure.py depth [SCENARIO]
    .venv/bin/python docs/topics/laundry_measure.py seeds [COUNT]
    .venv/bin/python docs/topics/laundry_measure.py calibrate

``angles``: where one lump carried by its lifter leaves the wall, against arccos(Fr) (the rig
of tests/machine/test_laundry.py). ``held-vs-free``: the scenario (default
experiments/walk_laundry.toml, whose segment times the windows assume) with its lumps held
(load.lump_hold_froude as set) and free (0): the spin's tub motion, the walk, the unbalance,
us/step by segment. ``cost``: us/step at its 100 rpm plateau and its 600 rpm spin from saved
states, the spin's lumps free and held, and the point load of the same mass at the spin,
alternated 3 x 2000 steps. ``depth``: how far the free lumps sink
into the wall at 31 s (the spin). ``seeds``: the unbalance at the spin (29-31 s) for lump_seed
0 .. COUNT - 1 (default 6). ``calibrate``: the ripple the spin supervisor reads at 100 rpm
on thesis_2002_designed with 8 kg wet (m_u at 0.2 m, the rest a balanced shell), m_u 0 to
0.8 kg m: the calibration of experiments/controllers/supervisor_designed.toml.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from washsim3d.analysis import signals
from washsim3d.inputs.scenario import load_scenario
from washsim3d.machine import laundry, names
from washsim3d.studies.experiment import make_simulation

SCENARIO = "experiments/walk_laundry.toml"
SPIN, RAMP = (29.0, 32.0), (18.0, 28.0)  # s: walk_laundry's settled spin hold, its ramp up


def angles() -> None:
    sys.path.insert(0, str(Path("tests/machine").resolve()))
    import test_laundry as rig

    params = rig.laundry_params(
        {
            "load.lump_count": 1,
            "load.lump_radius": 0.03,
            "load.cloth_drum_friction": 0.0,
            "drum.lifter_height": 0.05,
        }
    )
    model = rig.build_model(params, constraints=rig.DRUM_ONLY)
    g = params.physics.gravity
    for froude in (0.3, 0.5, 0.7, 0.9):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        w = rig.omega_for(froude, laundry.lump_centre_radius(params), g)
        data.ctrl[model.actuator(names.DRUM_SERVO).id] = w
        data.qvel[model.joint(names.DRUM_SPIN).dofadr[0]] = w
        mujoco.mj_forward(model, data)
        geom, body = model.geom(names.lump_geom(0)).id, model.body(names.lump(0)).id
        wall = {model.geom(names.drum_wall(k)).id for k in range(laundry.WALL_SEGMENTS)}
        axis = data.xpos[model.body(names.DRUM).id].copy()
        radii, left = [], math.nan
        for _ in range(int(3.0 / rig.STEP)):
            mujoco.mj_step(model, data)
            y, z = data.xpos[body][1] - axis[1], data.xpos[body][2] - axis[2]
            phi = math.degrees(math.atan2(y, z))
            on = rig.lump_wall_force(model, data, geom, wall) > 0
            if 100 < phi < 150 and on:
                radii.append(math.hypot(y, z))
            if radii and phi < 100 and not on:
                left = phi
                break
        measured = w * w * float(np.median(radii)) / g
        expected = math.degrees(math.acos(measured))
        print(f"Fr {measured:.4f}: left the wall {left:.2f} deg from the top, arccos(Fr) {expected:.2f} deg")


def held_vs_free(path: str = SCENARIO) -> None:
    base = load_scenario(path)
    out = {}
    for label, froude in (("held", base.params.load.lump_hold_froude), ("free", 0.0)):
        scenario = base.with_changes({"machine.set.load.lump_hold_froude": froude})
        sim = make_simulation(scenario)
        marks: list[tuple[float, float]] = []
        start = time.perf_counter()
        trajectory = sim.run(
            scenario.duration_s,
            progress=lambda t, marks=marks, start=start: marks.append((t, time.perf_counter() - start)),
            progress_every_s=1.0,
        )
        mark, step = np.array(marks), sim.model.opt.timestep
        t = trajectory["time"]
        spin = (t >= SPIN[0]) & (t <= SPIN[1])

        def cost(a: float, b: float, mark: np.ndarray = mark, step: float = step) -> float:
            rows = np.flatnonzero((mark[:, 0] > a) & (mark[:, 0] <= b))
            first, last = rows[0] - 1, rows[-1]
            return float((mark[last, 1] - mark[first, 1]) / ((mark[last, 0] - mark[first, 0]) / step) * 1e6)

        yz = trajectory["tub_displacement_m"][spin][:, 1:]
        cabinet = trajectory["cabinet_position_m"][spin][:, :2]
        out[label] = {
            "spin_tub_amplitude_mm": float(trajectory["tub_peak_amplitude_m"][spin].max() * 1e3),
            "spin_tub_yz_rms_mm": float(np.sqrt((yz**2).sum(axis=1).mean()) * 1e3),
            "walk_mm": float(signals.walk_distance(trajectory) * 1e3),
            "walk_spin_mm": float(np.hypot(*(cabinet[-1] - cabinet[0])) * 1e3),
            "unbalance_spin_kg_m": float(np.median(trajectory["unbalance_kg_m"][spin])),
            "us_per_step": {
                "tumble": cost(0, 8),
                "distribution": cost(8, 18),
                "ramp": cost(*RAMP),
                "spin": cost(28, 32),
            },
            "hold": sim.laundry_hold.summary() if sim.laundry_hold is not None else None,
        }
        print(label, json.dumps(out[label]))


def cost() -> None:
    from washsim3d.sim.laundry_hold import LaundryHold

    scenario = load_scenario(SCENARIO).with_changes({"machine.set.load.lump_hold_froude": 0.0})
    sim = make_simulation(scenario)
    m, d = sim.model, sim.washer.data
    states = {}
    for label, until in (("distribution", 16.0), ("spin", 30.0)):  # the 100 rpm plateau, the spin
        sim.run(until - d.time) if d.time > 0 else sim.run(until)
        states[label] = (d.qpos.copy(), d.qvel.copy(), d.act.copy(), d.time, sim.tables.state.copy())
    hold = LaundryHold(m, d, sim.params, sample_dt=0.01)
    point = scenario.with_changes({"load.model": "point", "load.balanced_kg": 7.0, "load.unbalance_kg": 1.0})
    psim = make_simulation(point)
    psim.run(30.0)
    found: dict[str, list[float]] = {"distribution": [], "spin free": [], "spin held": [], "spin point": []}
    for _ in range(3):
        for label in ("distribution", "spin free", "spin held"):
            saved = states[label.split()[0]]
            d.qpos[:], d.qvel[:], d.act[:] = saved[0], saved[1], saved[2]
            d.time = saved[3]
            sim.tables.state[:] = saved[4]
            mujoco.mj_forward(m, d)
            if label == "spin held":
                for i in range(len(hold.lumps)):
                    hold._hold(i)
            with sim.stepper():
                start = time.perf_counter()
                mujoco.mj_step(m, d, 2000)
                found[label].append((time.perf_counter() - start) / 2000 * 1e6)
            for i in np.flatnonzero(hold.held):
                hold._release(int(i))
        with psim.stepper():
            start = time.perf_counter()
            mujoco.mj_step(psim.model, psim.washer.data, 2000)
            found["spin point"].append((time.perf_counter() - start) / 2000 * 1e6)
    for label, values in found.items():
        print(label, "us/step", [round(v) for v in values])


def depth(path: str = SCENARIO) -> None:
    from washsim3d.sim.laundry_hold import LaundryHold

    scenario = load_scenario(path).with_changes({"machine.set.load.lump_hold_froude": 0.0})
    sim = make_simulation(scenario)
    trajectory = sim.run(31.0)
    local = LaundryHold(sim.model, sim.washer.data, sim.params, sample_dt=0.01)._local()
    beyond = np.hypot(local[:, 1], local[:, 2]) - laundry.lump_centre_radius(sim.params)
    speed = float(trajectory["drum_speed_rpm"][-1])
    print(f"{speed:.0f} rpm: lump centres beyond R - r by {np.round(beyond * 1e3, 2)} mm")


def seeds(count: str = "6") -> None:
    """The unbalance the distribution leaves for the spin, by starting heap (load.lump_seed)."""
    base = load_scenario(SCENARIO)
    for seed in range(int(count)):
        trajectory = make_simulation(base.with_changes({"load.lump_seed": seed})).run(31.0)
        spin = (trajectory["time"] >= SPIN[0]) & (trajectory["time"] <= 31.0)
        moment = float(np.median(trajectory["unbalance_kg_m"][spin]))
        axial = float(np.median(trajectory["unbalance_axial_m"][spin])) * 1e3
        amplitude = float(trajectory["tub_peak_amplitude_m"][spin].max()) * 1e3
        print(
            f"seed {seed}: m_u {moment:.3f} kg m at x = {axial:.1f} mm, spin tub amplitude {amplitude:.2f} mm"
        )


def calibrate() -> None:
    """The ripple estimator's calibration on the reference machine at its 100 rpm plateau, with
    the supervisor_designed.toml windows (1.5 s settle, 1.8 s: three turns)."""
    from washsim3d.machine.parameter_sets import thesis_2002_designed
    from washsim3d.quantities import override
    from washsim3d.studies.ripple import measured_ripple

    base = thesis_2002_designed()
    radius = base.load.unbalance_radius
    for tenth in range(9):
        moment = tenth / 10
        wet = {"load.unbalance_mass": moment / radius, "load.balanced_mass": 8.0 - moment / radius}
        std = measured_ripple(override(base, wet), speed_rpm=100.0, measure_s=1.8)
        print(f"m_u {moment:.1f} kg m: ripple {std:.4f} rpm")


if __name__ == "__main__":
    command, *rest = sys.argv[1:] or ["angles"]
    commands = {
        "angles": angles,
        "held-vs-free": held_vs_free,
        "cost": cost,
        "depth": depth,
        "seeds": seeds,
        "calibrate": calibrate,
    }
    commands[command](*rest)
