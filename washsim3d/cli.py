"""The ``washsim3d`` command line. Stable: users' scripts call it; ``--json`` for machines.

Every command parses its options, runs its study and prints the result. Bad input exits
with code 2 and one line that names the field, the value and what is allowed (another
process writing the same directory included); a diverging simulation exits with code 3 and
says when and why; Ctrl-C or SIGTERM exits with code 130 and one line saying what was kept
(``run`` and ``sweep`` mark the run in progress interrupted; the same command again
resumes); anything else exits with code 1 and one line naming the crash log that holds the
traceback. No traceback reaches the terminal.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from washsim3d.cli_parser import EXIT_INPUT, attributed, build_parser, machine, number_list
from washsim3d.errors import InputError, SimulationDiverged, SimulationInterrupted
from washsim3d.machine.params import SdofParams
from washsim3d.studies import interrupts
from washsim3d.studies.rundir import check_directory

__all__ = ["EXIT_CRASH", "EXIT_DIVERGED", "EXIT_INPUT", "EXIT_INTERRUPTED", "build_parser", "main"]

EXIT_CRASH = 1
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report Ctrl-C


class _Interrupted(Exception):
    """A command stopped by Ctrl-C or SIGTERM, with the line to print."""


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

    speeds = number_list("--speeds-rpm", args.speeds_rpm)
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
    from washsim3d.studies.modes import modes

    found = modes(machine(args), max_freq_hz=args.max_freq_hz)
    rows = [m.as_dict() for m in found]
    table = [f"{'f [Hz]':>8} {'rpm':>7} {'zeta':>6}  mode"]
    table += [f"{m.freq_hz:8.3f} {m.freq_hz * 60:7.1f} {m.damping_ratio:6.3f}  {m.label}" for m in found]
    _emit(args, rows, table)


def cmd_validate_sdof(args: argparse.Namespace) -> None:
    from washsim3d.studies.validate_sdof import DEFAULT_SPEEDS_RPM, LADDER, run_ladder

    known = [name for name, _ in LADDER]
    configurations = args.configurations.split(",") if args.configurations else known
    for name in configurations:
        if name not in known:
            raise InputError("--configurations", name, "comma-separated names from " + ", ".join(known))
    speeds = (
        number_list("--speeds-rpm", args.speeds_rpm, minimum=1.0) if args.speeds_rpm else DEFAULT_SPEEDS_RPM
    )
    rows = run_ladder(machine(args), speeds_rpm=tuple(speeds), configurations=tuple(configurations))
    table = [f"{'configuration':<18} {'rpm':>7} {'SDOF X [mm]':>12} {'MJCF X [mm]':>12} {'error':>8}"]
    table += [
        f"{r.configuration:<18} {r.speed_rpm:7.1f} {r.sdof_amplitude_m * 1e3:12.3f} "
        f"{r.mjcf_amplitude_m * 1e3:12.3f} {r.rel_error * 100:7.2f}%"
        for r in rows
    ]
    _emit(args, [r.as_dict() for r in rows], table)


def cmd_spin(args: argparse.Namespace) -> None:
    from washsim3d.studies import steady

    if not args.speed_rpm > 0 or not math.isfinite(args.speed_rpm):
        raise InputError("--speed-rpm", args.speed_rpm, "a number > 0 (rpm)")
    if not args.settle_s >= 0:
        raise InputError("--settle-s", args.settle_s, "a number >= 0 (s)")
    params = machine(args)
    row = steady.spin(params, speed_rpm=args.speed_rpm, settle_s=args.settle_s)
    _emit(args, row, steady.table(row, params=params))


def cmd_mr_loop(args: argparse.Namespace) -> None:
    from washsim3d.machine.dampers import check_voltage
    from washsim3d.studies import mr_loops

    volts = [check_voltage(v, field="--volts") for v in number_list("--volts", args.volts)]
    if not (args.freq_hz > 0 and math.isfinite(args.freq_hz)):
        raise InputError("--freq-hz", args.freq_hz, "a frequency > 0 Hz")
    if not (args.amplitude_m > 0 and math.isfinite(args.amplitude_m)):
        raise InputError("--amplitude-m", args.amplitude_m, "an amplitude > 0 m")
    out = args.crash_dir = Path(args.out)
    result = mr_loops.mr_loops(
        args.params,
        volts=volts,
        freq_hz=args.freq_hz,
        amplitude_m=args.amplitude_m,
        out=out,
        force=args.force,
    )
    figure = "matplotlib not installed (pip install -e '.[figures]')"
    from viz.figures import have_matplotlib, mr_loops_figure

    if have_matplotlib():
        mr_loops_figure(Path(result["loops"]), out / "mr_loops.png")
        figure = str(out / "mr_loops.png")
    _emit(args, result["rows"], mr_loops.table(result, figure=figure))


def cmd_estimate_unbalance(args: argparse.Namespace) -> None:
    from washsim3d.studies import unbalance

    # the loads' ranges first: a bad one is refused before the parameters are looked at
    unbalance.check_loads(balanced_kg=args.balanced_kg, unbalance_kg=args.unbalance_kg)
    row = unbalance.estimate(
        machine(args),
        balanced_kg=args.balanced_kg,
        unbalance_kg=args.unbalance_kg,
        table_path=Path(args.table) if args.table else None,
        workers=args.workers,
        say=lambda text: print(text, file=sys.stderr),
    )
    _emit(args, row, unbalance.table(row))


def cmd_run(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from washsim3d.inputs.scenario import load_scenario
    from washsim3d.studies import experiment

    scenario = load_scenario(args.scenario)
    out = args.crash_dir = Path(args.out) if args.out else Path("runs") / scenario.name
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
        summary = experiment.run_scenario(scenario, out, force=args.force, progress=progress)
    finally:  # an interruption (RunInterrupted: its directory marked, one line) passes through
        bar.close()
    _emit(args, summary, experiment.table(summary, scenario=scenario, out=out))


def cmd_sweep(args: argparse.Namespace) -> None:
    from washsim3d.studies.sweep import SweepInterrupted, load_sweep, progress_line, run_sweep

    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", args.workers, "a whole number >= 1")
    sweep = load_sweep(args.sweep)
    out = args.crash_dir = Path(args.out) if args.out else Path("runs") / sweep.name
    done = {"n": 0}

    def on_done(run_id: str, summary: dict) -> None:
        done["n"] += 1
        if not args.json:
            print(progress_line(done["n"], run_id, summary), file=sys.stderr)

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
    from washsim3d.control.registry import CONTROLLERS
    from washsim3d.machine.dampers import check_voltage
    from washsim3d.studies.compare_controllers import SPIN_PROGRAM, compare_controllers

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
        from washsim3d.inputs.scenario import load_scenario

        scenario = load_scenario(args.scenario)
        params, program = scenario.params, scenario.program
    else:
        params, program = machine(args), SPIN_PROGRAM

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
    from viz import figures

    if not figures.have_matplotlib():
        raise InputError("figures", "matplotlib", "installed: pip install -e '.[figures]'")
    out = args.crash_dir = Path(args.out)
    check_directory(out)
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
    recording = Path(args.run_dir) / "recording.rrd"
    if not recording.exists():
        raise InputError(
            "RUN_DIR", args.run_dir, "a run directory with recording.rrd (washsim3d run writes it)"
        )
    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    subprocess.run([viewer, str(recording)], check=False)


def cmd_bench(args: argparse.Namespace) -> None:
    from washsim3d.studies.bench import run_bench, table

    if args.repeats < 1:
        raise InputError("--repeats", args.repeats, "a whole number >= 1")

    def say(text: str) -> None:
        if not args.json:
            print(text, file=sys.stderr)

    result = run_bench(repeats=args.repeats, quick=args.quick, say=say)
    _emit(args, result, table(result))


def cmd_step_study(args: argparse.Namespace) -> None:
    from washsim3d.inputs.scenario import load_scenario
    from washsim3d.studies.step_study import step_study, table

    scenario = load_scenario(args.scenario)
    steps = tuple(v * 1e-3 for v in number_list("--steps-ms", args.steps_ms, minimum=1e-3))
    result = step_study(
        scenario,
        timesteps=steps,
        say=(lambda s: None) if args.json else (lambda s: print(s, file=sys.stderr)),
    )
    _emit(args, result, table(result))


def _crash(args: argparse.Namespace, err: Exception) -> str:
    """Write the traceback to ``crash-<time>.log`` (in the command's directory if it has one,
    else the working directory); the line to print."""
    text = "".join(traceback.format_exception(err))
    name = f"crash-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}.log"
    places = [Path.cwd()]
    crash_dir = getattr(args, "crash_dir", None)
    if crash_dir is not None and Path(crash_dir).is_dir():
        places.insert(0, Path(crash_dir).absolute())
    what = f"{args.command} failed: {type(err).__name__}: {' '.join(str(err).split())}"  # one line
    for place in places:
        try:
            (place / name).write_text(text)
        except OSError:
            continue
        return f"{what} (full traceback in {place / name}; please attach it to a bug report)"
    return f"{what} (the traceback could not be written to {' or '.join(map(str, places))})"


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    with interrupts.installed():
        try:
            globals()[f"cmd_{args.run}"](args)
        except InputError as err:
            print(f"washsim3d: error: {attributed(err, args)}", file=sys.stderr)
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
        except Exception as err:  # a bug or the system (a full disk): one line, the rest in a file
            print(f"washsim3d: error: {_crash(args, err)}", file=sys.stderr)
            return EXIT_CRASH
    return 0


if __name__ == "__main__":
    sys.exit(main())
