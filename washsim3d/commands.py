"""The commands of the ``washsim3d`` command line: one ``cmd_<name>`` function a subcommand
(parse its options, run its study, print the result), listed in :data:`COMMANDS`.
:func:`washsim3d.cli.main` runs one and turns its errors into exit codes.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from washsim3d.cli_parser import input_file, machine, machine_label, number_list
from washsim3d.errors import InputError
from washsim3d.studies.interrupts import held_signals
from washsim3d.studies.rundir import check_directory

# A command's optional figure comes after its results are written, and its first matplotlib
# import loads C extensions: a SIGINT or SIGTERM that cuts that import can abort the
# interpreter at exit ("Fatal Python error", SIGABRT: 1 sweep in 40 stopped just as it ended,
# 2026-12-25). Held over the figure (held_signals), the signal arrives after it: exit 130.


class _Interrupted(Exception):
    """A command stopped by Ctrl-C or SIGTERM, with the line to print."""


def _emit(args: argparse.Namespace, rows: Any, table: list[str], *, machine: str | None = None) -> None:
    """The result as JSON (``--json``) or as its table; ``machine``: the machine it ran, the
    first line of the table and a ``machine`` key of the JSON (of each row of a list)."""
    if machine is not None:
        table = [f"machine: {machine}", *table]
        if isinstance(rows, dict):
            rows = {"machine": machine, **rows}
        elif isinstance(rows, list):
            rows = [{"machine": machine, **r} if isinstance(r, dict) else r for r in rows]
    if args.json:
        json.dump(rows, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print("\n".join(table))


# --- commands -----------------------------------------------------------------------------


def cmd_sdof(args: argparse.Namespace) -> None:
    from washsim3d.studies import sdof_steady

    speeds = number_list("--speeds-rpm", args.speeds_rpm)
    given = {f: getattr(args, f) for f in sdof_steady.OPTIONS if getattr(args, f) is not None}
    params = machine(args)
    rows = sdof_steady.steady_rows(speeds, given, base=params.to_sdof())
    label = machine_label(params, args) + " (SDOF reduction)"
    changed = ", ".join(f"{sdof_steady.OPTIONS[f]} {v:g}" for f, v in given.items())
    _emit(args, rows, sdof_steady.table(rows), machine=label + (f" with {changed}" if changed else ""))


def cmd_modes(args: argparse.Namespace) -> None:
    from washsim3d.studies.modes import modes, table

    if not args.max_freq_hz > 0:
        raise InputError("--max-freq-hz", args.max_freq_hz, "a frequency > 0 Hz")
    if args.stroke_m is not None and not args.stroke_m > 0:
        raise InputError("--stroke-m", args.stroke_m, "a stroke amplitude > 0 m")
    from washsim3d.machine.model import check_buildable

    params = machine(args)
    check_buildable(params)  # before the resonance stroke: an absurd load has none to find
    found = modes(params, max_freq_hz=args.max_freq_hz, stroke_m=args.stroke_m, state=args.state)
    _emit(args, [m.as_dict() for m in found], table(found), machine=machine_label(params, args))


class _CheckFailed(Exception):
    """``check`` found a rule that fails: exit 1 after the table (not a crash)."""


def cmd_check(args: argparse.Namespace) -> None:
    from washsim3d.cli_parser import set_changes
    from washsim3d.studies import check

    if args.scenario is not None:
        _path("SCENARIO", args.scenario)
    from washsim3d.inputs.main_job import main_machine

    # neither a scenario nor --params: the main job's machine
    name = args.params if args.params is not None or args.scenario is not None else main_machine()
    params, program = check.machine_and_program(args.scenario, name, set_changes(args.set))
    rows = check.check(params, program)
    _emit(args, rows, check.table(rows, params=params, program=program), machine=machine_label(params, args))
    if not check.passed(rows):
        raise _CheckFailed


def cmd_validate_sdof(args: argparse.Namespace) -> None:
    from washsim3d.machine.drive import MAX_SPEED_RPM
    from washsim3d.studies import validate_sdof

    configurations = validate_sdof.configurations(args.configurations)
    speeds = (
        number_list("--speeds-rpm", args.speeds_rpm, minimum=1.0, maximum=MAX_SPEED_RPM)
        if args.speeds_rpm is not None
        else validate_sdof.DEFAULT_SPEEDS_RPM
    )
    params = machine(args)
    rows = validate_sdof.run_ladder(params, speeds_rpm=tuple(speeds), configurations=configurations)
    _emit(args, [r.as_dict() for r in rows], validate_sdof.table(rows), machine=machine_label(params, args))


def cmd_spin(args: argparse.Namespace) -> None:
    from washsim3d.studies import steady

    steady.check_spin(speed_rpm=args.speed_rpm, settle_s=args.settle_s)
    main_job = args.scenario is None and args.params is None
    if main_job:  # the main job as it runs (its load, floor and step)
        from washsim3d.inputs.main_job import MAIN_SCENARIO, main_machine

        args.scenario = str(MAIN_SCENARIO)
    if args.scenario is not None:  # the scenario's machine with its load and floor
        from washsim3d.cli_parser import set_changes
        from washsim3d.inputs.scenario import load_scenario
        from washsim3d.quantities import override

        if args.params is not None:
            raise InputError("--params", args.params, "either a SCENARIO or --params, not both")
        params = override(load_scenario(_path("SCENARIO", args.scenario)).params, set_changes(args.set))
    else:
        params = machine(args)
    row = steady.spin(params, speed_rpm=args.speed_rpm, settle_s=args.settle_s)
    label = machine_label(params, args)
    if main_job:
        label = f"{main_machine()} (the main job, experiments/walk_nominal.toml: its load, floor and step)"
    elif args.scenario is not None:
        label += f" (from {args.scenario}: its machine, load, floor and physics step)"
    _emit(args, row, steady.table(row, params=params), machine=label)


def cmd_mr_loop(args: argparse.Namespace) -> None:
    from washsim3d.machine.dampers import check_voltage
    from washsim3d.studies import mr_loops

    volts = [check_voltage(v, field="--volts") for v in number_list("--volts", args.volts)]
    mr_loops.check_stroke(freq_hz=args.freq_hz, amplitude_m=args.amplitude_m)
    out = args.crash_dir = _path("--out", args.out)
    result = mr_loops.mr_loops(
        args.mr_model,
        volts=volts,
        freq_hz=args.freq_hz,
        amplitude_m=args.amplitude_m,
        out=out,
        force=args.force,
    )
    figure = "matplotlib not installed (pip install -e '.[figures]')"
    from washsim3d.viz.figures import have_matplotlib, mr_loops_figure

    with held_signals():  # the figure's imports uncut (above)
        if have_matplotlib():
            mr_loops_figure(Path(result["loops"]), out / "mr_loops.png")
            figure = str(out / "mr_loops.png")
    _emit(args, result["rows"], mr_loops.table(result, figure=figure))


def cmd_estimate_unbalance(args: argparse.Namespace) -> None:
    from washsim3d.studies import unbalance

    # the loads' ranges first: a bad one is refused before the parameters are looked at
    unbalance.check_loads(balanced_kg=args.balanced_kg, unbalance_kg=args.unbalance_kg)
    if args.workers < 1:
        raise InputError("--workers", args.workers, "a whole number >= 1")
    params = machine(args)
    row = unbalance.estimate(
        params,
        balanced_kg=args.balanced_kg,
        unbalance_kg=args.unbalance_kg,
        table_path=_path("--table", args.table) if args.table is not None else None,
        workers=args.workers,
        say=lambda text: print(text, file=sys.stderr),
    )
    _emit(args, row, unbalance.table(row), machine=machine_label(params, args))


def cmd_run(args: argparse.Namespace) -> None:
    from tqdm import tqdm

    from washsim3d.inputs.scenario import load_scenario
    from washsim3d.studies import experiment

    scenario = load_scenario(args.scenario)
    out = args.crash_dir = _path("--out", args.out) if args.out is not None else Path("runs") / scenario.name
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

    live = None
    if getattr(args, "view", False):  # streamed to a viewer spawned as the machine's run starts
        from washsim3d.viz.live import LiveRecording

        live = LiveRecording.spawn(f"washsim3d_{scenario.name}", scenario.params)
    try:
        summary = experiment.run_scenario(scenario, out, force=args.force, progress=progress, live=live)
    finally:  # an interruption (RunInterrupted: its directory marked, one line) passes through
        bar.close()
        if live is not None:
            live.close()
    _emit(args, summary, experiment.table(summary, scenario=scenario, out=out))


def viewer_command(recording: Path) -> list[str]:
    """The command that opens ``recording`` in the Rerun viewer (``rerun`` on the PATH, else
    beside this Python)."""
    import shutil

    return [shutil.which("rerun") or str(Path(sys.executable).with_name("rerun")), str(recording)]


def cmd_sweep(args: argparse.Namespace) -> None:
    from washsim3d.studies.sweep import SweepInterrupted, load_sweep, run_sweep

    _check_workers(args)
    sweep = load_sweep(args.sweep)
    out = args.crash_dir = _path("--out", args.out) if args.out is not None else Path("runs") / sweep.name
    on_done = _run_progress(args)
    try:
        results = run_sweep(args.sweep, out, workers=args.workers, scheduler=args.scheduler, on_done=on_done)
    except SweepInterrupted as err:
        raise _Interrupted(str(err)) from None
    figure = None
    keys = set(sweep.grid_keys)
    walk_map = {"load.unbalance_kg", "program.spin_rpm"} <= keys
    by_unbalance = {"load.unbalance_kg", "load.unbalance_position"} <= keys
    if walk_map or by_unbalance:  # else matplotlib is not even imported
        from washsim3d.viz.figures import have_matplotlib, walk_map_figure

        with held_signals():  # the figure's imports uncut (above)
            if have_matplotlib() and walk_map:
                figure = walk_map_figure(results, out / "walk_map.png", base=sweep.base)
            elif have_matplotlib():
                from washsim3d.viz.walk_unbalance import walk_against_unbalance_figure

                png = out / "walk_against_unbalance.png"
                figure = walk_against_unbalance_figure(out, png, base=sweep.base)
    rows = {"results": str(results), "runs": len(sweep.runs), "figure": str(figure) if figure else None}
    _emit(args, rows, [f"{len(sweep.runs)} runs: {results}" + (f"; walk map: {figure}" if figure else "")])


def cmd_evaluate(args: argparse.Namespace) -> None:
    from washsim3d.analysis import paired
    from washsim3d.inputs.ensemble import load_ensemble
    from washsim3d.studies import evaluate, sequential
    from washsim3d.studies.sweep import SweepInterrupted

    _check_workers(args)
    ensemble_file = input_file(args, "ensemble", "ENSEMBLE", "an ensemble TOML file")
    if ensemble_file is None:
        raise InputError("ENSEMBLE", None, "an ensemble TOML file, e.g. experiments/ensembles/held_out.toml")
    out = args.crash_dir = _path("--out", args.out) if args.out is not None else None
    on_done = _run_progress(args)

    def run(ensemble, entries, where):  # noqa: ANN001, ANN202
        args.crash_dir = where
        return evaluate.run_entries(
            ensemble,
            entries,
            where,
            workers=args.workers,
            scheduler=args.scheduler,
            on_done=on_done,
            say=_say,
        )

    try:
        if args.cases == "auto":
            auto = sequential.run_auto(
                ensemble_file,
                args.controllers,
                args.reference,
                out,
                seed=args.seed,
                batch=args.batch,
                max_cases=args.max_cases,
                resolution_m=args.resolution_mm * 1e-3,
                run=run,
                say=_say,
            )
            ensemble, rows, comparison, out = auto["ensemble"], auto["rows"], auto["paired"], auto["out"]
        else:
            ensemble = load_ensemble(ensemble_file, seed=args.seed, cases=args.cases, say=_say)
            entries, reference = evaluate.with_reference(args.controllers, args.reference, ensemble)
            out = out or Path("runs") / f"evaluate_{ensemble.name}_s{ensemble.seed}"
            rows = run(ensemble, entries, out)
            comparison = paired.paired(rows, reference)
    except SweepInterrupted as err:
        raise _Interrupted(err.message("evaluate")) from None
    stats = evaluate.statistics(rows)
    lines = evaluate.table(stats, ensemble=ensemble, out=out) + paired.table(comparison)
    if args.cases == "auto":
        lines += [
            f"  {r['controller']} stopped at {r['stopped_at_cases']} cases: {r['stopped']}"
            for r in comparison
        ]
    stats = paired.merge(stats, comparison)
    from washsim3d.viz.figures import have_matplotlib

    with held_signals():  # the figure's imports uncut (above)
        if have_matplotlib():
            from washsim3d.viz.ensemble_figures import walk_amplitude_figure

            title = f"{ensemble.name}, seed {ensemble.seed}, {len(ensemble.cases)} cases"
            figure = walk_amplitude_figure(stats, out / "walk_vs_amplitude.png", title=title)
            lines.append(f"figure: {figure}" if figure else "figure: none (no controller finished a case)")
    _emit(args, stats, lines)


def cmd_design(args: argparse.Namespace) -> None:
    from washsim3d.studies import design
    from washsim3d.studies.sweep import SweepInterrupted

    _check_workers(args)
    if args.trials is not None and args.trials < 1:
        raise InputError("--trials", args.trials, "a whole number >= 1")
    spec = design.load_spec(args.spec)
    default = Path("runs") / f"design_{spec.name}"
    out = args.crash_dir = _path("--out", args.out) if args.out is not None else default
    from tqdm import tqdm

    bar = tqdm(total=args.trials or spec.data.trials, unit="trial", disable=args.json, file=sys.stderr)

    def progress(done: int, total: int, best: float | None) -> None:
        bar.total, bar.n = total, done
        if best is not None:
            bar.set_postfix_str(f"best J {best * 1e3:.2f} mm")
        bar.refresh()

    try:
        result = design.run_design(
            spec, out, trials=args.trials, workers=args.workers, scheduler=args.scheduler, progress=progress
        )
    except SweepInterrupted as err:
        raise _Interrupted(f"{err.message('design')} (the study resumes from its finished trials)") from None
    finally:
        bar.close()
    _emit(args, result, design.table(result))


def _say(text: str) -> None:
    """A progress line on stderr (a long validation)."""
    print(f"washsim3d: {text}", file=sys.stderr, flush=True)


def _run_progress(args: argparse.Namespace) -> Callable[[str, dict], None]:
    """A sweep's or an evaluation's per-run callback: one progress line per finished run on
    stderr (none with --json)."""
    from washsim3d.studies.sweep import progress_line

    done = {"n": 0}

    def on_done(run_id: str, summary: dict) -> None:
        done["n"] += 1
        if not args.json:
            print(progress_line(done["n"], run_id, summary), file=sys.stderr)

    return on_done


def _check_workers(args: argparse.Namespace) -> None:
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", args.workers, "a whole number >= 1")


def cmd_compare_controllers(args: argparse.Namespace) -> None:
    from washsim3d.studies import compare_controllers as study

    volts = args.mr_constant_volts
    names, models = study.check_choices(controllers=args.controllers, models=args.models, volts=volts)
    scenario_file = input_file(args, "scenario", "SCENARIO", "a scenario file")
    if scenario_file is not None:
        from washsim3d.inputs.scenario import load_scenario

        if args.params is not None or args.set:
            raise InputError("--params", args.params, "either a SCENARIO or --params/--set, not both")
        scenario = load_scenario(scenario_file)
        params, program = scenario.params, scenario.program
    else:
        from washsim3d.machine.model import check_buildable

        params, program = machine(args), study.SPIN_PROGRAM
        check_buildable(params)  # before the SDOF runs: an absurd value ran out of memory there

    def progress(row: dict) -> None:
        if not args.json:
            print(f"  {row['controller']:<22} {row['model']:<4} done", file=sys.stderr)

    rows = study.compare_controllers(
        params, names, program=program, models=models, volts=volts, progress=progress
    )
    _emit(args, rows, study.table(rows), machine=machine_label(params, args))


def cmd_figures(args: argparse.Namespace) -> None:
    from washsim3d.viz import figures

    if not figures.have_matplotlib():
        raise InputError("figures", "matplotlib", "installed: pip install -e '.[figures]'")
    out = args.crash_dir = _path("--out", args.out)
    check_directory(out)
    made, notes = figures.all_figures(
        out,
        mr_loops=_path("--mr-loops", args.mr_loops),
        validation=_path("--validation", args.validation),
        run_dir=_path("--run", args.run_dir),
    )
    _emit(args, {"figures": [str(p) for p in made], "notes": notes}, [str(p) for p in made] + notes)


def cmd_export(args: argparse.Namespace) -> None:
    from washsim3d.studies import export

    paths = export.export(args.run_dir, fmt=args.fmt, out=args.out)
    _emit(args, [str(p) for p in paths], export.table(paths))


class _NoViewer(Exception):
    """``view`` cannot start the Rerun viewer here (no display): exit 1 with this one line."""


def cmd_view(args: argparse.Namespace) -> None:
    import os
    import subprocess

    recording = Path(args.run_dir) / "recording.rrd"
    if not recording.exists():
        raise InputError(
            "RUN_DIR", args.run_dir, "a run directory with recording.rrd (washsim3d run writes it)"
        )
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise _NoViewer(
            f"view needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); headless, the run is"
            f" {recording}: copy it and open it with rerun {recording.name} on a machine with a display,"
            " or read the run with washsim3d export / washsim3d figures (washsim3d run --out DIR writes"
            " DIR/recording.rrd)"
        )
    command = viewer_command(recording)
    try:
        code = subprocess.run(command, check=False).returncode
    except OSError as err:  # no viewer executable, or not runnable
        raise InputError("view", command[0], f"the Rerun viewer, runnable ({err.strerror})") from None
    if code != 0:  # a display that refuses, a recording it cannot read: its own message is above
        raise InputError(
            "RUN_DIR",
            args.run_dir,
            f"a recording the Rerun viewer opens (it exited with code {code}; its message is above: "
            "a display it cannot open, or a damaged recording.rrd)",
        )
    result = {"recording": str(recording), "viewer": command, "viewer_exit_code": code}
    _emit(args, result, [f"viewed {recording} ({' '.join(command)})"])


def cmd_bench(args: argparse.Namespace) -> None:
    from washsim3d.studies.bench import run_bench, table

    if args.repeats < 1:
        raise InputError("--repeats", args.repeats, "a whole number >= 1")

    def say(text: str) -> None:
        if not args.json:
            print(text, file=sys.stderr)

    if args.kinds is not None:  # the ratio of each controller kind (washsim3d.studies.bench_kinds)
        from washsim3d.studies.bench_kinds import kind_costs, kinds_table, parse_kinds

        kinds = parse_kinds(args.kinds)
        result = kind_costs(kinds, repeats=args.repeats, quick=args.quick, say=say)
        _emit(args, result, kinds_table(result))
        return
    result = run_bench(repeats=args.repeats, quick=args.quick, say=say)
    _emit(args, result, table(result))


def cmd_step_study(args: argparse.Namespace) -> None:
    from washsim3d.inputs.programs import EXPERIMENT_DIR
    from washsim3d.inputs.scenario import load_scenario
    from washsim3d.inputs.scenario_schema import WALK_MAX_TIMESTEP_S, parameter_meta
    from washsim3d.studies.step_study import step_study, table

    scenario_file = input_file(args, "scenario", "SCENARIO", "a scenario file")
    scenario = load_scenario(
        scenario_file if scenario_file is not None else EXPERIMENT_DIR / "step_study.toml"
    )
    # the steps a scenario may set: physics.timestep's declared floor, a walk's narrower maximum
    meta = parameter_meta("physics.timestep")
    low, high = (
        meta["floor"] or meta["gt"] or 0.0,
        min(meta["le"] or WALK_MAX_TIMESTEP_S, WALK_MAX_TIMESTEP_S),
    )
    steps = tuple(
        v * 1e-3 for v in number_list("--steps-ms", args.steps_ms, minimum=low * 1e3, maximum=high * 1e3)
    )
    result = step_study(
        scenario,
        timesteps=steps,
        say=(lambda s: None) if args.json else (lambda s: print(s, file=sys.stderr)),
    )
    _emit(args, result, table(result))


def _path(flag: str, text: str) -> Path:
    """A path option: not empty (``Path("")`` is the working directory)."""
    if not text.strip():
        raise InputError(flag, text, "a path (not empty)")
    return Path(text)


def cmd_rig(args: argparse.Namespace) -> None:
    from washsim3d.studies import rigs

    def within(flag: str, value: float, low: float, high: float, what: str, unit: str) -> None:
        if not (low <= value <= high):
            raise InputError(flag, value, f"{what} of at least {low:g} {unit}, at most {high:g} {unit}")

    # each rig checks only its own options (the parser gives each rig only those)
    if args.rig == "bumper":
        within("--speed-m-s", args.speed_m_s, rigs.MIN_SPEED_M_S, rigs.MAX_SPEED_M_S, "a speed", "m/s")
    elif args.rig in ("foot", "bumper-static"):
        within("--force-n", args.force_n, rigs.MIN_FORCE_N, rigs.MAX_FORCE_N, "a push", "N")
    params = machine(args)
    if args.rig == "damper":
        result = rigs.damper_loop(
            params, kind=args.damper, amplitude_m=args.amplitude_m, freq_hz=args.freq_hz, volts=args.volts
        )
    elif args.rig == "bumper":
        result = rigs.bumper_impact(params, speed_m_s=args.speed_m_s, wall=args.wall)
    elif args.rig == "foot":
        result = rigs.foot(params, force_n=args.force_n)
    else:
        result = rigs.bumper_static(params, force_n=args.force_n)
    _emit(args, result, rigs.table(result), machine=machine_label(params, args))


def cmd_params(args: argparse.Namespace) -> None:
    from washsim3d.cli_parser import set_changes
    from washsim3d.studies import params_list

    params = machine(args)
    found = params_list.rows(params, set_changes(args.set))
    _emit(args, found, params_list.table(found), machine=machine_label(params, args))


def cmd_report(args: argparse.Namespace) -> None:
    from washsim3d.studies.report import report

    out = _path("--out", args.out) if args.out is not None else None
    written = report(_path("RUN_OR_STUDY_DIR", args.directory), out)
    _emit(args, written, [f"{written['kind']} report: {written['page']}", *written["figures"]])


COMMANDS: dict[str, Callable[[argparse.Namespace], None]] = {
    "sdof": cmd_sdof,
    "modes": cmd_modes,
    "validate_sdof": cmd_validate_sdof,
    "spin": cmd_spin,
    "mr_loop": cmd_mr_loop,
    "estimate_unbalance": cmd_estimate_unbalance,
    "run": cmd_run,
    "sweep": cmd_sweep,
    "evaluate": cmd_evaluate,
    "design": cmd_design,
    "compare_controllers": cmd_compare_controllers,
    "figures": cmd_figures,
    "export": cmd_export,
    "view": cmd_view,
    "bench": cmd_bench,
    "step_study": cmd_step_study,
    "rig": cmd_rig,
    "check": cmd_check,
    "report": cmd_report,
    "params": cmd_params,
}
"""Each subcommand's function, by the parser's ``run`` name (the subcommand, dashes as underscores)."""
