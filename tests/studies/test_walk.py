"""Walk experiments: friction against Den Hartog, no phantom walk, run directories, scenarios."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS

from washsim3d.errors import InputError
from washsim3d.inputs.programs import DEFAULT_PROGRAM, load_program
from washsim3d.inputs.scenario import load_scenario, scenario_from_dict
from washsim3d.machine.model import Constraints, build_model
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.machine.physics import Washer
from washsim3d.quantities import override
from washsim3d.sim.simulation import Simulation
from washsim3d.studies.experiment import run_scenario
from washsim3d.studies.sweep import RESULT_KEYS
from washsim3d.trajectory import Trajectory


def _push(
    mu: float,
    ratio: float,
    *,
    freq_hz: float = 2.0,
    duration_s: float = 4.0,
    normal: list[float] | None = None,
    changes: dict | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The rigid machine (tub, drum and bumper pads locked) pushed by P cos(wt), P = ratio
    mu N, at floor level under its centre of mass (a rigid block does not rock). Starts at
    the steady no-drift velocity of the Den Hartog solution. Returns time and cabinet x
    (``normal``: appended with the feet's total normal force after each step, N;
    ``changes``: machine parameters overridden besides the floor's mu)."""
    # the pads are locked too: a rigid block has no internal DOFs (free, their 225 Hz
    # slides shift the stick-slip amplitude at ratio 5 from +4.7 % to +5.3 %)
    model = build_model(
        override(thesis_2002(), {"floor.friction": mu, **(changes or {})}),
        constraints=Constraints(tub_dofs=(), drum_locked=True),
    )
    washer = Washer(model)
    washer.reset_home()
    d = washer.data
    mass = float(model.body_subtreemass[washer.cabinet_body])
    f0 = mu * mass * -model.opt.gravity[2]
    omega, push = 2 * math.pi * freq_hz, ratio * f0
    if ratio > 1:
        start = math.asin(-math.pi * f0 / (2 * push)) / omega  # velocity zero crossing
        d.qvel[0] = f0 * (math.pi / (2 * omega) + start) / mass
    centre = d.subtree_com[washer.cabinet_body].copy()
    time, x = [], []
    for _ in range(int(round(duration_s / model.opt.timestep))):
        force = np.array([push * math.cos(omega * d.time), 0.0, 0.0])
        arm = np.array([centre[0], centre[1], 0.0]) - d.xipos[washer.cabinet_body]
        d.xfrc_applied[washer.cabinet_body] = [*force, *np.cross(arm, force)]
        mujoco.mj_step(model, d)
        time.append(d.time)
        x.append(washer.cabinet_position()[0])
        if normal is not None:
            normal.append(float(washer.foot_forces()[:, 2].sum()))
    return np.array(time), np.array(x)


@pytest.mark.parametrize("ratio", [2.0, 3.0, 5.0])
def test_sliding_amplitude_matches_den_hartog(ratio):
    # REFERENCES.md, Den Hartog 1930 (k -> 0): a block under P cos wt on a Coulomb floor
    # slides without stops for P/F0 >= 1.862 with X = P/(m w^2) sqrt(1 - (pi F0 / 2P)^2).
    # mu = 0.1: at mu = 0.3 a 5 mu N push makes the 0.85 m tall machine rock on its feet
    # (the inertial moment (P - mu N) h exceeds W a), which the rigid block does not do.
    # 5 %: the bound (MuJoCo's soft contacts over-slide slightly); measured -0.2,
    # -1.5, +4.7 %.
    mu, freq = 0.1, 2.0
    time, x = _push(mu, ratio, freq_hz=freq)
    last = time > time[-1] - 1.0
    amplitude = (x[last].max() - x[last].min()) / 2
    f0, push, omega = mu * 77 * 9.81, ratio * mu * 77 * 9.81, 2 * math.pi * freq
    expected = push / (77 * omega**2) * math.sqrt(1 - (math.pi * f0 / (2 * push)) ** 2)
    assert amplitude == pytest.approx(expected, rel=0.05)


def test_normal_force_while_sliding_is_rigid_statics_on_rubber_feet():
    # Rigid-body statics (the rigid block: no vertical motion): the feet carry the weight,
    # sum N = m g, while the block slides back and forth (issue 14, fidelity review R1
    # test 3). Bound: rms within 5 % of m g (the issue's). Measured at ratio 2 (0.5 ms):
    # rubber feet 19 N (2.6 %), the same at 0.125 ms; the contact feet 551 N (their soft
    # contact chatters); at ratio 5 the rubber-footed block rocks on its feet (583 N), which
    # the rigid block does not (mjcf/washer/README.md, Feet).
    normal: list[float] = []
    time, x = _push(0.1, 2.0, normal=normal, changes={"cabinet.foot_kind": "rubber"})
    weight = 77 * 9.81
    residual = np.array(normal) - weight
    sliding = np.abs(np.gradient(x, time)) > 2e-3  # m/s: while it slides
    assert sliding.mean() > 0.5
    assert np.sqrt(np.mean(residual[sliding] ** 2)) < 0.05 * weight


def test_no_sliding_below_mu_n():
    # Below mu N a Coulomb block does not slide at all (exact); soft contacts creep.
    # At P = 0.8 mu N (mu = 0.3, wet floor) the drift over 30 s stays < 0.1 mm (issue bound).
    time, x = _push(0.3, 0.8, duration_s=30.0)
    assert np.abs(x - x[0]).max() < 1e-4


def test_full_default_program_without_unbalance_does_not_walk():
    # No phantom walk: with zero unbalance nothing drives the cabinet sideways, so the
    # exact walk is 0; the whole default program (170 s) walks < 1 mm (issue bound).
    params = override(thesis_2002(), {"load.unbalance_mass": 0.0, "floor.friction": 0.3})
    trajectory = Simulation(params, program=load_program(DEFAULT_PROGRAM), sample_dt=0.05).run()
    xy = trajectory["cabinet_position_m"][:, :2]
    assert np.linalg.norm(xy[-1] - xy[0]) < 1e-3


SHORT = {
    "name": "short_walk",
    "load": {"unbalance_kg": 3.5},
    "floor": {"mu": 0.3},
    "program": {
        "segment": [
            {"kind": "ramp", "to_rpm": 100.0, "duration_s": 3.0},
            {"kind": "hold", "speed_rpm": 100.0, "duration_s": 3.0},
            {"kind": "ramp", "to_rpm": 600.0, "duration_s": 10.0},
            {"kind": "hold", "speed_rpm": 600.0, "duration_s": 4.0},
        ]
    },
    "outputs": {"recording": False},
}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "short"
    scenario = scenario_from_dict(SHORT, where="test", base_dir=None)
    return out, run_scenario(scenario, out)


def test_heavy_unbalance_on_a_wet_floor_walks_and_says_where(short_run):
    # 3.5 kg at 0.2 m through resonance on mu = 0.3: the 3D machine walks measurably; the
    # summary says in which segment and at which speeds, and gives the baseline.
    out, summary = short_run
    for key in RESULT_KEYS:  # every column of a sweep's results table
        assert key in summary
    assert summary["walk_m"] > 0.005
    assert summary["baseline_walk_m"] < 1e-3
    most = summary["walked_most_in"]
    assert most["kind"] == "ramp" and most["speed_rpm_min"] < 155 < most["speed_rpm_max"]  # through resonance
    assert summary["first_slide_rpm"] is not None
    saved = json.loads((out / "summary.json").read_text())
    assert saved["walk_m"] == pytest.approx(summary["walk_m"], rel=1e-12)
    trajectory = Trajectory.load(out / "trajectory.npz")
    assert trajectory.units["cabinet_position_m"] == "m"


def test_saved_scenario_reruns_to_the_same_numbers(short_run, tmp_path):
    out, summary = short_run
    again = run_scenario(load_scenario(out / "scenario.toml"), tmp_path / "again")
    assert again["walk_m"] == summary["walk_m"]
    first = Trajectory.load(out / "trajectory.npz")
    second = Trajectory.load(tmp_path / "again" / "trajectory.npz")
    assert np.array_equal(first["cabinet_position_m"], second["cabinet_position_m"])


def test_run_directory_is_not_overwritten_without_force(short_run):
    out, _ = short_run
    before = (out / "summary.json").read_text()
    with pytest.raises(InputError, match="--force"):
        run_scenario(scenario_from_dict(SHORT, where="test", base_dir=None), out)
    assert (out / "summary.json").read_text() == before


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('name = "x"\ncolour = "red"\n[program]\nfile = "programs/default_1000.toml"\n', "colour"),
        ('name = "x"\n[floor]\nmu = "wet"\n[program]\nfile = "programs/default_1000.toml"\n', "floor.mu"),
        (
            'name = "x"\n[run]\nduration_s = -5.0\n[program]\nfile = "programs/default_1000.toml"\n',
            "run.duration_s",
        ),
        ('name = "x"\n[floor]\nmu = 0.3\n', "program"),
        (
            'name = "x"\n[load]\nunbalance_radius_m = 0.3\n[program]\nfile = "programs/default_1000.toml"\n',
            "load.unbalance_radius_m",
        ),
    ],
)
def test_bad_scenario_files_exit_2_naming_key_and_file(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    (tmp_path / "programs").mkdir()
    (tmp_path / "programs" / "default_1000.toml").write_text(DEFAULT_PROGRAM.read_text())
    out = subprocess.run(
        [sys.executable, "-m", "washsim3d", "run", str(path), "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert out.returncode == 2
    line = out.stderr.strip().splitlines()[-1]
    assert "Traceback" not in out.stderr
    assert str(path) in line and key in line


def test_every_experiment_file_validates():
    from washsim3d.studies.sweep import load_sweep

    for path in sorted(EXPERIMENTS.glob("*.toml")):
        if path.name.endswith("_sweep.toml"):
            assert load_sweep(path).runs
        else:
            assert load_scenario(path).duration_s > 0


# --- sweeps ---------------------------------------------------------------------------------

MINI_SWEEP = """
name = "mini"
scenario = "short.toml"
[grid]
"load.unbalance_kg" = [0.0, 3.5]
"program.spin_rpm" = [400.0, 600.0]
[set]
"run.baseline" = false
"outputs.trajectory" = false
"""


@pytest.fixture
def mini_sweep(tmp_path):
    import tomli_w

    from washsim3d.inputs.scenario import scenario_from_dict as parse

    short = dict(SHORT)
    parse(short, where="check", base_dir=None)
    (tmp_path / "short.toml").write_text(tomli_w.dumps(short))
    path = tmp_path / "mini_sweep.toml"
    path.write_text(MINI_SWEEP)
    return path


# slow (20 s): test_reliability_resume.py and test_interruption.py resume sweeps in the default suite
@pytest.mark.slow
def test_sweep_table_and_resume_only_the_missing_runs(mini_sweep, tmp_path):
    import csv

    from washsim3d.studies.sweep import run_sweep

    out = tmp_path / "sweep"
    results = run_sweep(mini_sweep, out, workers=2)
    rows = list(csv.DictReader(results.open()))
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    heavy = [float(r["walk_m"]) for r in rows if r["load.unbalance_kg"] == "3.5"]
    light = [float(r["walk_m"]) for r in rows if r["load.unbalance_kg"] == "0.0"]
    assert min(heavy) > 10 * max(light)
    # an interrupted sweep: one run's summary is missing; re-running redoes only that one
    victim = out / rows[1]["run_id"] / "summary.json"
    victim.unlink()
    kept = {
        r["run_id"]: (out / r["run_id"] / "summary.json").stat().st_mtime_ns for r in rows if r != rows[1]
    }
    redone = []
    run_sweep(mini_sweep, out, workers=1, on_done=lambda run_id, _: redone.append(run_id))
    assert redone == [rows[1]["run_id"]]
    for run_id, mtime in kept.items():
        assert (out / run_id / "summary.json").stat().st_mtime_ns == mtime
    again = list(csv.DictReader((out / "results.csv").open()))
    assert [r["walk_m"] for r in again] == [r["walk_m"] for r in rows]


# slow (24 s): tests/studies/test_interruption.py kills sweeps at random moments in the default suite
@pytest.mark.slow
def test_killed_sweep_resumes(mini_sweep, tmp_path):
    # SIGKILL the sweep as soon as its first run has finished; finished runs stay whole
    # and the next invocation completes the rest.
    import csv
    import time

    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "washsim3d", "sweep", str(mini_sweep), "--out", str(out), "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "results.csv").exists() and len((out / "results.csv").read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    proc.kill()
    proc.wait(timeout=30)
    finished = list(csv.DictReader((out / "results.csv").open()))
    assert 1 <= len(finished) < 4
    for row in finished:
        json.loads((out / row["run_id"] / "summary.json").read_text())  # whole, parseable
    done = subprocess.run(
        [sys.executable, "-m", "washsim3d", "sweep", str(mini_sweep), "--out", str(out), "--workers", "2"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
