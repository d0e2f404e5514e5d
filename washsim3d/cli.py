"""The ``washsim3d`` command line. Stable: users' scripts call it; ``--json`` for machines.

Bad input exits with code 2 and one line that names the field, the value and what is
allowed; a diverging simulation exits with code 3 and says when and why; Ctrl-C or SIGTERM
exits with code 130 and one line saying what was kept (``run`` and ``sweep`` mark the run in
progress interrupted; the same command again resumes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any, NoReturn

from washsim3d.errors import InputError, SimulationDiverged, SimulationInterrupted
from washsim3d.params import MachineParams, SdofParams, override, parameter_set

EXIT_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report Ctrl-C


class _Interrupted(Exception):
    """A command stopped by Ctrl-C or SIGTERM, with the line to print."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")


def _number_list(option: str, text: str, *, minimum: float = 0.0) -> list[float]:
    values = []
    for item in text.split(","):
        try:
            value = float(item)
        except ValueError:
            raise InputError(option, item, f"comma-separated numbers >= {minimum:g}") from None
        if not math.isfinite(value) or value < minimum:
            raise InputError(option, item, f"comma-separated numbers >= {minimum:g}")
        values.append(value)
    return values


def _parse_value(text: str) -> Any:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _machine(args: argparse.Namespace) -> MachineParams:
    """The parameter set named by --params with the --set PATH=VALUE overrides applied."""
    params = parameter_set(args.params)
    changes = {}
    for item in args.set or []:
        path, sep, value = item.partition("=")
        if not sep:
            raise InputError("--set", item, "PATH=VALUE, e.g. load.unbalance_mass=2.0")
        changes[path.strip()] = _parse_value(value.strip())
    return override(params, changes)


def _add_machine_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default="thesis_2002", help="parameter set (default thesis_2002)")
    parser.add_argument(
        "--set", action="append", metavar="PATH=VALUE", help="override a parameter, e.g. floor.friction=0.3"
    )


def _emit(args: argparse.Namespace, rows: Any, table: list[str]) -> None:
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print("\n".join(table))


# --- commands -----------------------------------------------------------------------------

_SDOF_OPTIONS = {
    "mass": "--mass",
    "stiffness": "--stiffness",
    "damping": "--damping",
    "unbalance": "--unbalance",
    "friction": "--mu",
    "machine_mass": "--machine-mass",
}


def cmd_sdof(args: argparse.Namespace) -> None:
    from washsim3d import sdof

    speeds = _number_list("--speeds-rpm", args.speeds_rpm)
    given = {f: getattr(args, f) for f in _SDOF_OPTIONS if getattr(args, f) is not None}
    try:
        p = SdofParams(**given)
    except InputError as err:
        raise InputError(_SDOF_OPTIONS[err.field], err.value, err.allowed) from None
    rows = []
    for rpm in speeds:
        omega = rpm * sdof.RPM
        rows.append(
            {
                "speed_rpm": rpm,
                "amplitude_m": float(sdof.amplitude(omega, p)),
                "phase_rad": float(sdof.phase(omega, p)),
                "f_ver_n": float(sdof.vertical_force(omega, p)),
                "f_rsf_n": float(sdof.resistive_sliding_force(omega, p)),
            }
        )
    table = [f"{'rpm':>8} {'X [mm]':>9} {'phase':>7} {'F_ver [N]':>10} {'F_rsf [N]':>10}"]
    table += [
        f"{r['speed_rpm']:8.1f} {r['amplitude_m'] * 1e3:9.3f} {r['phase_rad']:7.3f} "
        f"{r['f_ver_n']:10.1f} {r['f_rsf_n']:10.1f}"
        for r in rows
    ]
    _emit(args, rows, table)


def cmd_modes(args: argparse.Namespace) -> None:
    from washsim3d.modes import modes

    found = modes(_machine(args), max_freq_hz=args.max_freq_hz)
    rows = [m.as_dict() for m in found]
    table = [f"{'f [Hz]':>8} {'rpm':>7} {'zeta':>6}  mode"]
    table += [f"{m.freq_hz:8.3f} {m.freq_hz * 60:7.1f} {m.damping_ratio:6.3f}  {m.label}" for m in found]
    _emit(args, rows, table)


def cmd_validate_sdof(args: argparse.Namespace) -> None:
    from washsim3d.validate import DEFAULT_SPEEDS_RPM, LADDER, compare

    known = [name for name, _ in LADDER]
    configurations = args.configurations.split(",") if args.configurations else known
    for name in configurations:
        if name not in known:
            raise InputError("--configurations", name, "comma-separated names from " + ", ".join(known))
    speeds = (
        _number_list("--speeds-rpm", args.speeds_rpm, minimum=1.0) if args.speeds_rpm else DEFAULT_SPEEDS_RPM
    )
    rows = compare(_machine(args), speeds_rpm=tuple(speeds), configurations=tuple(configurations))
    table = [f"{'configuration':<18} {'rpm':>7} {'SDOF X [mm]':>12} {'MJCF X [mm]':>12} {'error':>8}"]
    table += [
        f"{r.configuration:<18} {r.speed_rpm:7.1f} {r.sdof_amplitude_m * 1e3:12.3f} "
        f"{r.mjcf_amplitude_m * 1e3:12.3f} {r.rel_error * 100:7.2f}%"
        for r in rows
    ]
    _emit(args, [r.as_dict() for r in rows], table)


def cmd_spin(args: argparse.Namespace) -> None:
    from washsim3d import sdof
    from washsim3d.model import build_model
    from washsim3d.simulate import run_constant_speed

    if not args.speed_rpm > 0 or not math.isfinite(args.speed_rpm):
        raise InputError("--speed-rpm", args.speed_rpm, "a number > 0 (rpm)")
    if not args.settle_s >= 0:
        raise InputError("--settle-s", args.settle_s, "a number >= 0 (s)")
    params = _machine(args)
    steady = run_constant_speed(build_model(params), args.speed_rpm, settle_s=args.settle_s)
    row = steady.as_dict()
    p = params.to_sdof()
    omega = args.speed_rpm * sdof.RPM
    row["sdof_amplitude_m"] = float(sdof.amplitude(omega, p))
    row["sdof_f_rsf_n"] = float(sdof.resistive_sliding_force(omega, p))
    row["duration_s"] = float(steady.time[-1])
    table = [
        f"drum held at {args.speed_rpm:g} rpm for {row['duration_s']:.2f} s ({params.name}, "
        f"mu = {params.floor.friction:g}, m_u = {params.load.unbalance_moment:.3f} kg m)",
        "tub amplitude [mm]     x {:.3f}   y {:.3f}   z {:.3f}".format(*(steady.tub_amplitude * 1e3)),
        f"SDOF amplitude [mm]    {row['sdof_amplitude_m'] * 1e3:.3f} (eq. 2.5)",
        f"cabinet walk [mm]      {row['cabinet_walk_m'] * 1e3:.3f}   "
        f"yaw [mrad] {row['cabinet_yaw_rad'] * 1e3:.3f}",
        f"SDOF F_rsf [N]         {row['sdof_f_rsf_n']:.1f} (eq. 2.14; < 0 predicts sliding)",
    ]
    _emit(args, row, table)


def cmd_mr_loop(args: argparse.Namespace) -> None:
    from pathlib import Path

    import numpy as np

    from washsim3d.elements import check_voltage, mr_loop, mr_parameter_set

    volts = [check_voltage(v, field="--volts") for v in _number_list("--volts", args.volts)]
    if not (args.freq_hz > 0 and math.isfinite(args.freq_hz)):
        raise InputError("--freq-hz", args.freq_hz, "a frequency > 0 Hz")
    if not (args.amplitude_m > 0 and math.isfinite(args.amplitude_m)):
        raise InputError("--amplitude-m", args.amplitude_m, "an amplitude > 0 m")
    p = mr_parameter_set(args.params)
    out = Path(args.out)
    target = out / "mr_loops.npz"
    if target.exists() and not args.force:
        raise InputError("--out", str(out), "a directory without mr_loops.npz, or --force to overwrite")
    loops = [mr_loop(p, volts=v, freq_hz=args.freq_hz, amplitude_m=args.amplitude_m) for v in volts]
    rows = []
    for loop in loops:
        last = loop.time >= loop.time[-1] - 1.0 / args.freq_hz
        rows.append(
            {
                "volts": loop.volts,
                "f_max_n": float(loop.force[last].max()),
                "f_min_n": float(loop.force[last].min()),
                "energy_j": loop.energy_per_cycle(args.freq_hz),
            }
        )
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "mr_loops.tmp.npz"
    np.savez_compressed(
        tmp,
        volts=np.array(volts),
        time=np.array([lp.time for lp in loops]),
        x=np.array([lp.x for lp in loops]),
        v=np.array([lp.v for lp in loops]),
        force=np.array([lp.force for lp in loops]),
        freq_hz=args.freq_hz,
        amplitude_m=args.amplitude_m,
        params_name=args.params,
    )
    tmp.replace(target)
    figure = "matplotlib not installed (pip install -e '.[figures]')"
    from viz.figures import have_matplotlib, mr_loops_figure

    if have_matplotlib():
        mr_loops_figure(target, out / "mr_loops.png")
        figure = str(out / "mr_loops.png")
    table = [f"MR damper {args.params}: x = {args.amplitude_m:g} m sin(2 pi {args.freq_hz:g} t)"]
    table += [f"{'V':>5} {'F_max [N]':>10} {'F_min [N]':>10} {'E/cycle [J]':>12}"]
    table += [
        f"{r['volts']:5.2f} {r['f_max_n']:10.1f} {r['f_min_n']:10.1f} {r['energy_j']:12.3f}" for r in rows
    ]
    table += [f"loops: {target}", f"figure: {figure}"]
    _emit(args, rows, table)


def cmd_estimate_unbalance(args: argparse.Namespace) -> None:
    from pathlib import Path

    from washsim3d.unbalance import (
        BALANCED_GRID_KG,
        THESIS_800G_STD_RPM,
        UNBALANCE_GRID_KG,
        cached_table,
        ripple_std,
    )

    grid = BALANCED_GRID_KG
    if not grid[0] <= args.balanced_kg <= grid[-1]:
        raise InputError("--balanced-kg", args.balanced_kg, f"a load from {grid[0]:g} to {grid[-1]:g} kg")
    if not 0.0 <= args.unbalance_kg <= UNBALANCE_GRID_KG[-1]:
        raise InputError(
            "--unbalance-kg", args.unbalance_kg, f"a mass from 0 to {UNBALANCE_GRID_KG[-1]:g} kg"
        )
    params = _machine(args)
    # the table columns that bracket the load (one column when it is on the grid)
    loads = tuple(
        sorted({max(g for g in grid if g <= args.balanced_kg), min(g for g in grid if g >= args.balanced_kg)})
    )
    path = (
        Path(args.table)
        if args.table
        else Path("runs") / f"unbalance_table_{'_'.join(f'{g:g}' for g in loads)}.json"
    )
    print(
        f"look-up table: {len(loads) * len(UNBALANCE_GRID_KG)} runs of 26 s at 100 rpm (cached in {path})",
        file=sys.stderr,
    )
    table = cached_table(
        params, path, balanced_kg=loads, unbalance_kg=UNBALANCE_GRID_KG, workers=args.workers
    )
    std = ripple_std(params, balanced_kg=args.balanced_kg, unbalance_kg=args.unbalance_kg)
    row = {
        "std_rpm": std,
        "estimated_unbalance_kg": table.estimate(std, args.balanced_kg),
        "true_unbalance_kg": args.unbalance_kg,
        "balanced_kg": args.balanced_kg,
        "thesis_measured_std_rpm_at_800g": THESIS_800G_STD_RPM,
    }
    table_text = [
        f"speed-ripple std at 100 rpm (eq. 3.13): {std:.3f} rpm "
        f"(thesis, measured at 800 g: {THESIS_800G_STD_RPM} rpm)",
        f"estimated unbalance: {row['estimated_unbalance_kg'] * 1e3:.0f} g "
        f"(true {args.unbalance_kg * 1e3:.0f} g, balanced load {args.balanced_kg:g} kg)",
    ]
    _emit(args, row, table_text)


def cmd_run(args: argparse.Namespace) -> None:
    from pathlib import Path

    from tqdm import tqdm

    from washsim3d.experiment import run_scenario
    from washsim3d.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    stages = 2 if scenario.data.run.baseline else 1
    total = scenario.duration_s * stages
    bar = tqdm(
        total=round(total), unit="sim s", disable=args.json or not sys.stderr.isatty(), file=sys.stderr
    )
    done = {"machine": 0.0, "baseline": 0.0}

    def progress(stage: str, t: float) -> None:
        done[stage] = t
        bar.n = round(done["machine"] + done["baseline"])
        bar.set_description(stage)
        bar.refresh()

    try:
        summary = run_scenario(scenario, out, force=args.force, progress=progress)
    finally:  # an interruption (RunInterrupted: its directory marked, one line) passes through
        bar.close()
    mm = 1e3
    most = summary.get("walked_most_in") or {}
    table = [
        f"{scenario.name}: {scenario.duration_s:g} s program, run directory {out}",
        f"walk [mm]               {summary['walk_m'] * mm:9.3f}   (baseline without unbalance: "
        + (
            f"{summary['baseline_walk_m'] * mm:.3f})"
            if summary["baseline_walk_m"] is not None
            else "not run)"
        ),
        f"walk yaw [mrad]         {summary['walk_yaw_rad'] * mm:9.3f}",
        f"max tub amplitude [mm]  {summary['max_tub_amplitude_m'] * mm:9.3f}   "
        f"min clearance [mm] {summary['min_clearance_m'] * mm:.1f}, strikes {summary['strike_count']}",
        f"max F_ver, F_hor [N]    {summary['max_f_ver_n']:9.1f} {summary['max_f_hor_n']:9.1f}   "
        f"ratio {summary['f_hor_over_f_ver']:.2f} (thesis: 0.25)",
        "first slide [rpm]       "
        + ("none" if summary["first_slide_rpm"] is None else f"{summary['first_slide_rpm']:.0f}")
        + "   SDOF (eq. 2.14): "
        + ("none" if summary["sdof_first_slide_rpm"] is None else f"{summary['sdof_first_slide_rpm']:.0f}"),
        f"lift-off [s]            {summary['lift_off_s']:9.3f}",
        f"walked most in          segment {most.get('segment')} ({most.get('kind')}, "
        f"{most.get('speed_rpm_min', 0):.0f}-{most.get('speed_rpm_max', 0):.0f} rpm): "
        f"{most.get('path_m', 0) * mm:.2f} mm of path",
        f"SDOF vs 3D              {summary['sdof_vs_3d']}",
    ]
    _emit(args, summary, table)


def cmd_sweep(args: argparse.Namespace) -> None:
    from pathlib import Path

    from washsim3d.sweep import SweepInterrupted, load_sweep, run_sweep

    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", args.workers, "a whole number >= 1")
    sweep = load_sweep(args.sweep)
    out = Path(args.out) if args.out else Path("runs") / sweep.name
    done = {"n": 0}

    def on_done(run_id: str, summary: dict) -> None:
        done["n"] += 1
        if not args.json:
            status = summary.get("status", "ok")
            walk = summary.get("walk_m")
            if walk is not None:
                detail = f"walk {walk * 1e3:.2f} mm"
            elif status == "interrupted" and summary.get("time_s") is not None:
                detail = f"at t = {summary['time_s']:.2f} s ({summary.get('stage')} stage)"
            else:
                detail = summary.get("cause", "")
            print(f"[{done['n']}] {run_id}: {status} {detail}", file=sys.stderr)

    try:
        results = run_sweep(args.sweep, out, workers=args.workers, scheduler=args.scheduler, on_done=on_done)
    except SweepInterrupted as err:
        raise _Interrupted(str(err)) from None
    figure = None
    from viz.figures import have_matplotlib, walk_map_figure

    if have_matplotlib() and {"load.unbalance_kg", "program.spin_rpm"} <= set(sweep.grid_keys):
        figure = walk_map_figure(results, out / "walk_map.png", base=sweep.base)
    rows = {"results": str(results), "runs": len(sweep.runs), "figure": str(figure) if figure else None}
    _emit(args, rows, [f"{len(sweep.runs)} runs: {results}" + (f"; walk map: {figure}" if figure else "")])


def cmd_compare_controllers(args: argparse.Namespace) -> None:
    from washsim3d.compare import SPIN_PROGRAM, compare_controllers
    from washsim3d.control_registry import CONTROLLERS
    from washsim3d.elements import check_voltage

    names = tuple(args.controllers.split(",")) if args.controllers else CONTROLLERS
    for name in names:
        if name not in CONTROLLERS:
            raise InputError("--controllers", name, "comma-separated names from " + ", ".join(CONTROLLERS))
    models = tuple(args.models.split(","))
    for model in models:
        if model not in ("3d", "sdof"):
            raise InputError("--models", model, "3d, sdof or both")
    try:
        check_voltage(args.volts, field="--volts")
    except InputError as err:
        raise InputError(err.field, err.value, f"{err.allowed} (for mr_constant)") from None
    if args.scenario:
        from washsim3d.scenario import load_scenario

        scenario = load_scenario(args.scenario)
        params, program = scenario.params, scenario.program
    else:
        params, program = _machine(args), SPIN_PROGRAM

    def progress(row: dict) -> None:
        if not args.json:
            print(f"  {row['controller']:<22} {row['model']:<4} done", file=sys.stderr)

    rows = compare_controllers(
        params, names, program=program, models=models, volts=args.volts, progress=progress
    )
    table = [
        f"{'controller':<22} {'model':<5} {'peak X [mm]':>11} {'spin X [mm]':>11} {'F_ver [N]':>9} "
        f"{'F_hor [N]':>9} {'min F_rsf':>9} {'walk [mm]':>9} {'E [J]':>8}"
    ]
    for r in rows:
        if r["status"] != "ok":
            table.append(
                f"{r['controller']:<22} {r['model']:<5} diverged at {r['time_s']:.2f} s: {r['cause']}"
            )
            continue
        walk = "-" if r["walk_m"] is None else f"{r['walk_m'] * 1e3:9.2f}"
        table.append(
            f"{r['controller']:<22} {r['model']:<5} {r['peak_amplitude_m'] * 1e3:11.2f} "
            f"{r['steady_amplitude_m'] * 1e3:11.2f} {r['peak_f_ver_n']:9.1f} {r['peak_f_hor_n']:9.1f} "
            f"{r['min_f_rsf_n']:9.1f} {walk:>9} {r['energy_j']:8.0f}"
        )
    _emit(args, rows, table)


def cmd_figures(args: argparse.Namespace) -> None:
    from pathlib import Path

    from viz import figures

    if not figures.have_matplotlib():
        raise InputError("figures", "matplotlib", "installed: pip install -e '.[figures]'")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = figures.sdof_figure_data(out / "sdof_curves.npz")
    made = figures.thesis_figures(data, out)
    loops = Path(args.mr_loops)
    if loops.exists():
        figures.mr_loops_figure(loops, out / "fig_4_7.png")
        made.append(out / "fig_4_7.png")
    notes = []
    if not loops.exists():
        notes.append(f"Fig. 4.7: no {loops} (run washsim3d mr-loop first)")
    validation = Path(args.validation)
    if validation.exists():
        made.append(figures.validation_figure(validation, out))
    else:
        notes.append(f"3D amplitude figure: no {validation} (washsim3d validate-sdof --json > {validation})")
    run_dir = Path(args.run_dir)
    if (run_dir / "summary.json").exists():
        made += figures.run_figures(run_dir, out)
    else:
        notes.append(
            f"3D run figures: no {run_dir}/summary.json (run washsim3d run experiments/walk_nominal.toml)"
        )
    _emit(args, {"figures": [str(p) for p in made], "notes": notes}, [str(p) for p in made] + notes)


def cmd_view(args: argparse.Namespace) -> None:
    import shutil
    import subprocess
    from pathlib import Path

    recording = Path(args.run_dir) / "recording.rrd"
    if not recording.exists():
        raise InputError(
            "RUN_DIR", args.run_dir, "a run directory with recording.rrd (washsim3d run writes it)"
        )
    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    subprocess.run([viewer, str(recording)], check=False)


def cmd_bench(args: argparse.Namespace) -> None:
    from washsim3d.bench import run_bench, table

    if args.repeats < 1:
        raise InputError("--repeats", args.repeats, "a whole number >= 1")

    def say(text: str) -> None:
        if not args.json:
            print(text, file=sys.stderr)

    result = run_bench(repeats=args.repeats, quick=args.quick, say=say)
    _emit(args, result, table(result))


def cmd_step_study(args: argparse.Namespace) -> None:
    from washsim3d.scenario import load_scenario
    from washsim3d.step_study import step_study, table

    scenario = load_scenario(args.scenario)
    steps = tuple(v * 1e-3 for v in _number_list("--steps-ms", args.steps_ms, minimum=1e-3))
    result = step_study(
        scenario,
        timesteps=steps,
        say=(lambda s: None) if args.json else (lambda s: print(s, file=sys.stderr)),
    )
    _emit(args, result, table(result))


def cmd_rig(args: argparse.Namespace) -> None:
    from washsim3d import rigs

    params = _machine(args)
    if args.rig == "bumper":
        result = rigs.bumper_impact(params, speed_m_s=args.speed_m_s, wall=args.wall)
    else:
        result = rigs.bumper_static(params, force_n=args.force_n)
    _emit(args, result, rigs.table(result))


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="washsim3d", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("sdof", help="thesis SDOF steady state: amplitude, phase, F_ver, F_rsf")
    p.add_argument("--speeds-rpm", default="100,180,600", help="comma-separated drum speeds, rpm")
    p.add_argument("--mass", type=float, help="suspended mass M, kg (61)")
    p.add_argument("--stiffness", type=float, help="k_eq, N/m (16000)")
    p.add_argument("--damping", type=float, help="c_eq, N s/m (515)")
    p.add_argument("--unbalance", type=float, help="m_u, kg m (0.7)")
    p.add_argument("--mu", dest="friction", type=float, help="floor friction (0.4)")
    p.add_argument("--machine-mass", type=float, help="whole machine, kg (77)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_sdof)

    p = sub.add_parser("modes", help="suspension modes of the 3D machine (drum locked)")
    _add_machine_options(p)
    p.add_argument("--max-freq-hz", type=float, default=100.0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_modes)

    p = sub.add_parser("validate-sdof", help="3D machine constrained to 1 DOF (and released) vs eq. 2.5")
    _add_machine_options(p)
    p.add_argument("--speeds-rpm", help="comma-separated drum speeds, rpm (default: 11 from 60 to 1400)")
    p.add_argument(
        "--configurations", help="comma-separated: vertical, vertical+rotation, tub_6dof, free_cabinet"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_validate_sdof)

    p = sub.add_parser("spin", help="hold the drum at one speed: steady tub amplitude and cabinet walk")
    _add_machine_options(p)
    p.add_argument("--speed-rpm", type=float, default=180.0)
    p.add_argument("--settle-s", type=float, default=4.0, help="time before measuring, s")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_spin)

    p = sub.add_parser("run", help="run a scenario file headless and write its run directory")
    p.add_argument("scenario", help="scenario TOML file (experiments/*.toml)")
    p.add_argument("--out", help="run directory (default runs/<scenario name>)")
    p.add_argument("--force", action="store_true", help="overwrite a finished run directory")
    p.add_argument("--json", action="store_true", help="print summary.json instead of the table")
    p.set_defaults(run=cmd_run)

    p = sub.add_parser("sweep", help="run a grid of scenarios (resumable) into one results table")
    p.add_argument("sweep", help="sweep TOML file (experiments/*_sweep.toml)")
    p.add_argument("--out", help="directory (default runs/<sweep name>)")
    p.add_argument("--workers", type=int, help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (needs the 'dask' extra)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_sweep)

    p = sub.add_parser("compare-controllers", help="every controller through one spin program, 3D and SDOF")
    _add_machine_options(p)
    p.add_argument("--scenario", help="scenario file: its machine and program (default: thesis_2002 spin)")
    p.add_argument("--controllers", help="comma-separated subset (default: all)")
    p.add_argument("--models", default="3d,sdof", help="3d, sdof or both (default)")
    p.add_argument("--volts", type=float, default=0.3, help="voltage of mr_constant (thesis 5.1: 0.3 V)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_compare_controllers)

    p = sub.add_parser("figures", help="the thesis's SDOF figures and their 3D counterparts (matplotlib)")
    p.add_argument("--out", default="figures", help="directory (default figures/)")
    p.add_argument(
        "--run", dest="run_dir", default="runs/walk_nominal", help="run directory for the 3D figures"
    )
    p.add_argument("--mr-loops", default="runs/mr-loop/mr_loops.npz", help="saved loops for Fig. 4.7")
    p.add_argument(
        "--validation", default="runs/validate_sdof.json", help="saved validate-sdof --json output"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_figures)

    p = sub.add_parser("bench", help="cost of the full simulation vs the bare MuJoCo step, side by side")
    p.add_argument("--repeats", type=int, default=3, help="interleaved (full, bare) pairs (default 3)")
    p.add_argument("--quick", action="store_true", help="10 s of the scenario, no sweep or long run (smoke)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_bench)

    p = sub.add_parser("step-study", help="convergence of the physics step: each step vs 4x finer")
    p.add_argument("--scenario", default="experiments/step_study.toml", help="scenario file")
    p.add_argument("--steps-ms", default="1,0.5,0.25,0.125", help="comma-separated physics steps, ms")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_step_study)

    p = sub.add_parser("rig", help="component rigs: the tub launched at a wall (bumper), a static push")
    p.add_argument("rig", choices=("bumper", "bumper-static"))
    p.add_argument("--speed-m-s", type=float, default=0.3, help="launch speed, m/s (default 0.3)")
    p.add_argument("--wall", default="cabinet_back", help="wall geom struck (default cabinet_back)")
    p.add_argument("--force-n", type=float, default=500.0, help="static push, N (default 500)")
    _add_machine_options(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_rig)

    p = sub.add_parser("view", help="open a run's recording in the Rerun viewer")
    p.add_argument("run_dir")
    p.set_defaults(run=cmd_view)

    p = sub.add_parser("mr-loop", help="MR damper force loops under sinusoidal motion (thesis Fig. 4.7)")
    p.add_argument("--volts", default="0,0.75,1.5,2.25", help="comma-separated commanded voltages, 0-2.25 V")
    p.add_argument("--freq-hz", type=float, default=2.5)
    p.add_argument("--amplitude-m", type=float, default=0.015)
    p.add_argument("--params", default="spencer_1997", help="spencer_1997 or washer_mr")
    p.add_argument("--out", default="runs/mr-loop", help="directory for mr_loops.npz and the figure")
    p.add_argument("--force", action="store_true", help="overwrite existing loops")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_mr_loop)

    p = sub.add_parser("estimate-unbalance", help="unbalance from the 100 rpm speed ripple (thesis ch. 3)")
    _add_machine_options(p)
    p.add_argument("--balanced-kg", type=float, default=3.0)
    p.add_argument("--unbalance-kg", type=float, default=0.8)
    p.add_argument("--table", help="look-up table cache file (default runs/unbalance_table_<loads>.json)")
    p.add_argument("--workers", type=int, default=2, help="processes for the table (default 2)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_estimate_unbalance)
    return parser


def _interrupt(signum: int, frame: Any) -> None:
    """SIGINT and SIGTERM: a KeyboardInterrupt in the main thread, which the runs handle
    (washsim3d.experiment.interrupt). A second signal while the first one's is still pending
    (swallowed by a C callback, not yet raised again) ends the process as the default would."""
    experiment = sys.modules.get("washsim3d.experiment")  # no import in a signal handler
    if experiment is not None:
        if experiment.interrupt.pending:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
        experiment.interrupt(signum, frame)
    raise KeyboardInterrupt


def _unraisable(hook: Any) -> Any:
    """``hook``, less the KeyboardInterrupt a C callback swallowed during a run (the run
    raises it again: washsim3d.experiment.interrupt), so that an interruption prints one line."""

    def quiet(unraisable: Any) -> None:
        experiment = sys.modules.get("washsim3d.experiment")
        if experiment is not None and experiment.interrupt.pending:
            if isinstance(unraisable.exc_value, KeyboardInterrupt):
                return
        hook(unraisable)

    return quiet


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    experiment = sys.modules.get("washsim3d.experiment")
    if experiment is not None:  # main() called again in one process: a fresh start
        experiment.interrupt.clear()
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):  # Python's own or the default: ours
            if signal.getsignal(sig) in (signal.default_int_handler, signal.SIG_DFL):
                previous[sig] = signal.signal(sig, _interrupt)
    hook = sys.unraisablehook
    sys.unraisablehook = _unraisable(hook)
    try:
        args.run(args)
    except InputError as err:
        print(f"washsim3d: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except SimulationDiverged as err:
        print(f"washsim3d: {err}", file=sys.stderr)
        return EXIT_DIVERGED
    except (SimulationInterrupted, _Interrupted) as err:
        print(f"washsim3d: {err}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print("washsim3d: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        sys.unraisablehook = hook
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


if __name__ == "__main__":
    sys.exit(main())
