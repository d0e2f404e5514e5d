"""The ``washsim3d`` argument parser (every command, its options and their defaults) and the
parsing of option values: number lists, ``--params`` with ``--set PATH=VALUE``.

Each command's ``run`` default names its ``cmd_<name>`` function in :mod:`washsim3d.cli`.
"""

from __future__ import annotations

import argparse
import difflib
import math
import re
import textwrap
from typing import Any, NoReturn

from washsim3d.errors import InputError
from washsim3d.inputs.main_job import main_machine
from washsim3d.machine.parameter_sets import PARAMETER_SETS, parameter_set
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import override

EXIT_INPUT = 2
DESCRIPTION = (
    "washsim3d simulates a front-loading washing machine in 3D (MuJoCo): the tub shaken by its "
    "unbalanced laundry, the forces that reach the cabinet, and the cabinet walking on the floor, "
    "under passive, MR-damper or active suspension control. Beside every 3D result it puts the "
    "single-degree-of-freedom (SDOF) reduction of Türkay's 2002 thesis. Every command prints a "
    "table, or JSON with --json; bad input exits with code 2 and one line naming the field."
)


_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)
"""What argparse must read as a (negative) value, not an option: its own pattern knows only
``-1`` and ``-.5``, so ``--mass -inf`` or ``--mass -1e300`` said "expected one argument"."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit code 2, and ``-1e5``,
    ``-inf`` are values (refused by the option's type, naming the option and the value)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message}\n")

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        """A value outside a closed set (``choices``): the one-line InputError of every other
        bad input (the option, the value, the names allowed, the closest one)."""
        if action.choices is None or value in action.choices:
            return
        names = [str(c) for c in action.choices]
        field = (
            max(action.option_strings, key=len) if action.option_strings else (action.metavar or action.dest)
        )
        allowed = "one of " + ", ".join(names)
        close = difflib.get_close_matches(str(value), names, n=1)
        raise InputError(str(field), value, allowed + (f" (did you mean {close[0]!r}?)" if close else ""))


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions as written (paragraphs, the grouped command list) and every option's
    default shown one way, ``(default: X)``, where it has one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "(default:" not in text
            and default is not None
            and default is not False
            and default != argparse.SUPPRESS
            and (action.option_strings or action.nargs == "?")
        ):
            text += " (default: %(default)s)"
        return text


def real(text: str) -> float:
    """argparse type of a number option: a finite number in ASCII digits (``float`` alone
    would take "１２" or "nan")."""
    try:
        value = float(text) if text.isascii() else math.nan
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed; expected a finite number, e.g. 2.5")
    return value


def whole(text: str) -> int:
    """argparse type of a count option: a whole number in ASCII digits."""
    try:
        return int(text) if text.isascii() else int("x")
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed; expected a whole number, e.g. 2"
        ) from None


def cases_or_auto(text: str) -> int | str:
    """argparse type of ``evaluate --cases``: a whole number, or ``auto`` (batches until the
    paired comparison answers, washsim3d.studies.sequential)."""
    return "auto" if text == "auto" else whole(text)


def number_list(option: str, text: str, *, minimum: float = 0.0, maximum: float = math.inf) -> list[float]:
    """Comma-separated finite numbers from ``minimum`` to ``maximum`` (ASCII digits)."""
    allowed = f"comma-separated numbers >= {minimum:g}" + (
        f" and <= {maximum:g}" if math.isfinite(maximum) else ""
    )
    values = []
    for item in text.split(","):
        try:
            value = float(item) if item.isascii() else math.nan
        except ValueError:
            raise InputError(option, item, allowed) from None
        if not math.isfinite(value) or not minimum <= value <= maximum:
            raise InputError(option, item, allowed)
        values.append(value)
    return values


def parse_value(text: str) -> Any:
    """An int, a float or (anything else, full-width digits included) the text itself."""
    if not text.isascii():
        return text
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def machine(args: argparse.Namespace) -> MachineParams:
    """The parameter set named by --params (the main job's machine by default) with the --set
    PATH=VALUE overrides applied."""
    try:
        params = parameter_set(args.params or main_machine())
    except InputError as err:
        raise InputError("--params", err.value, err.allowed) from None
    return override(params, set_changes(args.set))


def machine_label(params: MachineParams, args: argparse.Namespace) -> str:
    """The machine a command ran, as its output names it: the parameter set and any --set."""
    changes = ", ".join(f"{k}={v}" for k, v in set_changes(getattr(args, "set", None)).items())
    return params.name + (f" with {changes}" if changes else "")


def set_changes(items: list[str] | None) -> dict[str, Any]:
    """The ``--set PATH=VALUE`` options as {path: value}; InputError names a malformed or
    repeated one."""
    changes: dict[str, Any] = {}
    for item in items or []:
        path, sep, value = item.partition("=")
        path = path.strip()
        if not sep or not path:
            raise InputError("--set", item, "PATH=VALUE, e.g. load.unbalance_mass=2.0")
        if path in changes:  # the last would win silently
            raise InputError("--set", item, f"each PATH once ({path} is set twice)")
        changes[path] = parse_value(value.strip())
    return changes


def attributed(err: InputError, args: argparse.Namespace) -> InputError:
    """A derived rule's error (a parameter the user did not set) named on the ``--set``
    parameters that caused it: the parameter set itself is valid, so they did."""
    changes = dict(item.partition("=")[::2] for item in getattr(args, "set", None) or [])
    changes = {k.strip(): v.strip() for k, v in changes.items()}
    allowed = re.sub(r"\d{16,}(\.\d*)?", lambda m: f"{float(m.group()):.4g}", err.allowed)  # no 120 digits
    if not changes or err.where or "." not in err.field or err.field.startswith("-") or err.field in changes:
        return err if allowed == err.allowed else InputError(err.field, err.value, allowed, where=err.where)
    values = [parse_value(v) for v in changes.values()]
    return InputError(
        ", ".join(changes),
        values[0] if len(values) == 1 else values,
        f"a value the machine can be built with (with it, {err.field} = {err.value!r}: expected {allowed})",
    )


# --- the commands ---------------------------------------------------------------------------

GROUPS = {
    "experiments": ("run", "sweep", "evaluate", "design", "compare-controllers"),
    "results": ("view", "report", "export", "figures"),
    "machine analyses": ("params", "sdof", "modes", "spin", "check", "estimate-unbalance", "mr-loop"),
    "rigs": ("rig",),
    "tool checks": ("validate-sdof", "step-study", "bench"),
}
"""The top help's command list, by topic (each command in one group; a test keeps them all)."""


SET_HELP = "override a machine parameter, e.g. floor.friction=0.3 (repeatable; see washsim3d params)"


def _parents() -> dict[str, argparse.ArgumentParser]:
    """The flags several commands share, each defined once (argparse parent parsers)."""
    json_ = argparse.ArgumentParser(add_help=False)
    json_.add_argument("--json", action="store_true", help="print the result as JSON instead of the table")

    def machine_parent(default: str, why: str) -> argparse.ArgumentParser:
        parent = argparse.ArgumentParser(add_help=False)
        parent.add_argument(
            "--params",
            choices=sorted(PARAMETER_SETS),
            default=default,
            metavar="NAME",
            help=f"machine parameter set: %(choices)s; the default is {why}; see washsim3d params",
        )
        parent.add_argument(
            "--set",
            action="append",
            metavar="PATH=VALUE",
            help=SET_HELP,
        )
        return parent

    machine_ = machine_parent(main_machine(), "the main job's machine (experiments/walk_nominal.toml)")
    # the SDOF validation checks the reduction eq. 2.5 holds for: the viscous machine whose
    # reduction is the thesis's Table 2.1 (a friction machine has no closed form to match)
    reduced = machine_parent("thesis_2002", "thesis_2002, whose reduction is the thesis's viscous SDOF")
    workers = argparse.ArgumentParser(add_help=False)
    workers.add_argument("--workers", type=whole, help="local worker processes (default: all cores)")
    workers.add_argument(
        "--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (needs the 'dask' extra)"
    )
    return {"json": json_, "machine": machine_, "thesis machine": reduced, "workers": workers}


def _machine_or_scenario(p: argparse.ArgumentParser, program: str = "") -> None:
    """``SCENARIO`` or ``--params``/``--set``: a command that studies a scenario's machine, or a
    parameter set's on ``program``."""
    p.add_argument(
        "--params",
        choices=sorted(PARAMETER_SETS),
        metavar="NAME",
        help=f"machine parameter set (%(choices)s){', on ' + program if program else ''}, instead of a"
        f" SCENARIO (default: the main job's machine, {main_machine()})",
    )
    p.add_argument("--set", action="append", metavar="PATH=VALUE", help=SET_HELP)


def _input_file(p: argparse.ArgumentParser, dest: str, metavar: str, text: str) -> None:
    """The input file, positional, with its old option spelling (``--scenario``, ``--ensemble``)
    kept as a hidden alias; :func:`input_file` reads either."""
    p.add_argument(dest, nargs="?", metavar=metavar, help=text)
    p.add_argument(f"--{dest}", dest=f"{dest}_option", help=argparse.SUPPRESS)


def input_file(args: argparse.Namespace, dest: str, metavar: str, allowed: str) -> str | None:
    """The input file given as the positional or its old option (not both)."""
    positional, option = getattr(args, dest), getattr(args, f"{dest}_option", None)
    if positional is not None and option is not None:
        raise InputError(f"--{dest}", option, f"either {metavar} or --{dest}, not both ({allowed})")
    return positional if positional is not None else option


def _fill(text: str) -> str:
    return "\n\n".join(textwrap.fill(" ".join(part.split()), width=88) for part in text.split("\n\n"))


def build_parser() -> argparse.ArgumentParser:
    from importlib.metadata import version

    parser = _Parser(prog="washsim3d", description=_fill(DESCRIPTION), formatter_class=_Formatter)
    parser.add_argument(
        "--version",
        action="version",
        version=f"washsim3d {version('washsim3d')}",
        help="print the version and exit",
    )
    # the commands are listed by topic in the epilog (_grouped), not in argparse's one list
    sub = parser.add_subparsers(
        dest="command",
        required=True,
        parser_class=_Parser,
        metavar="COMMAND",
        help="one of the commands below",
    )
    shared = _parents()
    summaries: dict[str, str] = {}

    def command(name: str, summary: str, description: str, *parents: str) -> argparse.ArgumentParser:
        summaries[name] = summary
        p = sub.add_parser(
            name,
            description=_fill(f"{summary[0].upper()}{summary[1:]}. {description}"),
            formatter_class=_Formatter,
            parents=[shared[k] for k in parents],
        )
        p.set_defaults(run=name.replace("-", "_"))
        return p

    # --- experiments
    p = command(
        "run",
        "run a scenario file headless and write its run directory",
        "The run directory holds the scenario as run, summary.json, trajectory.npz (and the"
        " baseline's, without unbalance) and recording.rrd for the Rerun viewer; the printed summary"
        " gives the walk, the tub's amplitude, the forces and a table per program segment.",
        "json",
    )
    p.add_argument(
        "scenario", metavar="SCENARIO", help="scenario TOML file, e.g. experiments/walk_nominal.toml"
    )
    p.add_argument("--out", help="run directory (default: runs/<scenario name>)")
    p.add_argument("--force", action="store_true", help="overwrite a finished run directory")
    p.add_argument(
        "--view",
        action="store_true",
        help="stream the run to a spawned Rerun viewer while it goes (recording.rrd is written as without)",
    )

    p = command(
        "sweep",
        "run a grid of scenarios into one results table",
        "Each grid point is a run directory; results.csv gathers their summaries. An interrupted"
        " sweep resumes where it stopped when the same command is given again.",
        "workers",
        "json",
    )
    p.add_argument("sweep", metavar="SWEEP", help="sweep TOML file, e.g. experiments/walk_map_sweep.toml")
    p.add_argument("--out", help="directory (default: runs/<sweep name>)")

    p = command(
        "evaluate",
        "run controllers on every case of an ensemble",
        "An ensemble is a seeded set of cases (loads, floors, machine spread). Each controller runs"
        " every case; the table gives the median and p90 walk and more, and each controller's"
        " paired difference from the reference.",
        "workers",
        "json",
    )
    _input_file(
        p,
        "ensemble",
        "ENSEMBLE",
        "ensemble TOML file, e.g. experiments/ensembles/held_out.toml",
    )
    p.add_argument(
        "--controllers", default="passive", help="comma-separated controller kinds and controller TOML files"
    )
    p.add_argument(
        "--reference",
        default="passive",
        help="the kind or controller file every other controller is paired against (it runs too)",
    )
    p.add_argument("--seed", type=whole, help="redraw the ensemble with this seed (default: the file's)")
    p.add_argument(
        "--cases",
        type=cases_or_auto,
        help="the first N cases (default: the file's count), or auto: seeded batches until every"
        " controller's paired p90-walk interval excludes zero or is narrower than --resolution-mm",
    )
    p.add_argument("--batch", type=whole, default=8, help="with --cases auto: cases per batch")
    p.add_argument("--max-cases", type=whole, default=128, help="with --cases auto: at most this many cases")
    p.add_argument(
        "--resolution-mm",
        type=real,
        default=5.0,
        help="with --cases auto: interval half-width that is enough, mm",
    )
    p.add_argument("--out", help="directory (default: runs/evaluate_<ensemble>_s<seed>)")

    p = command(
        "design",
        "optimise a controller's parameters on a training ensemble",
        "Optuna searches the parameters the design file names; the best controller is written as a"
        " controller TOML file and judged on a held-out ensemble. A rerun continues the study.",
        "workers",
        "json",
    )
    p.add_argument(
        "spec", metavar="DESIGN", help="design TOML file, e.g. experiments/designs/mr_schedule.toml"
    )
    p.add_argument("--out", help="directory (default: runs/design_<name>)")
    p.add_argument("--trials", type=whole, help="total trials (default: the file's); a rerun continues")

    p = command(
        "compare-controllers",
        "run every controller through one spin program, 3D and SDOF",
        "Each damper and active law runs the same program on the 3D machine and on its SDOF twin;"
        " the table gives peak and spin amplitude, forces, the least sliding margin, walk and energy.",
        "json",
    )
    _input_file(
        p,
        "scenario",
        "SCENARIO",
        "scenario file whose machine and program are used (default: --params on a 1000 rpm spin program)",
    )
    _machine_or_scenario(p, "a 1000 rpm spin program")
    p.add_argument("--controllers", help="comma-separated subset of the controller kinds (default: all)")
    p.add_argument("--models", default="3d,sdof", help="3d, sdof or both, comma-separated")
    p.add_argument(
        "--mr-constant-volts",
        type=real,
        default=0.3,
        help="the mr_constant controller's voltage, V (thesis 5.1: 0.3 V)",
    )

    # --- results
    p = command(
        "view",
        "open a run's recording in the Rerun viewer",
        "The viewer needs a display. Without one, open RUN_DIR/recording.rrd with rerun on a machine"
        " that has one, or read the run with washsim3d export and washsim3d figures.",
        "json",
    )
    p.add_argument(
        "run_dir",
        metavar="RUN_DIR",
        help="a run directory that holds recording.rrd (washsim3d run writes it)",
    )

    p = command(
        "export",
        "write a run's signals or a sweep's table as .mat, .csv or .parquet",
        "For MATLAB, spreadsheets or pandas: every signal of trajectory.npz with its unit, or a"
        " sweep's results.csv.",
        "json",
    )
    p.add_argument(
        "run_dir",
        metavar="RUN_DIR",
        help="a run directory (trajectory.npz) or a sweep directory (results.csv)",
    )
    p.add_argument(
        "--format", dest="fmt", required=True, choices=("mat", "csv", "parquet"), help="file format"
    )
    p.add_argument("--out", help="folder for the files (default: RUN_DIR)")

    p = command(
        "figures",
        "draw the thesis's SDOF figures and their 3D counterparts",
        "PNG files made with matplotlib (the 'figures' extra); figures whose inputs are missing are"
        " named with the command that makes them.",
        "json",
    )
    p.add_argument("--out", default="figures", help="directory for the PNG files")
    p.add_argument(
        "--run", dest="run_dir", default="runs/walk_nominal", help="run directory for the 3D figures"
    )
    p.add_argument(
        "--mr-loops", default="runs/mr-loop/mr_loops.npz", help="saved loops of washsim3d mr-loop (Fig. 4.7)"
    )
    p.add_argument(
        "--validation", default="runs/validate_sdof.json", help="saved washsim3d validate-sdof --json output"
    )

    # --- machine analyses
    p = command(
        "params",
        "list every settable machine parameter with its value, unit, range and source",
        "The paths are those --set PATH=VALUE and a scenario's [machine] set take; the value is the"
        " one the parameter set gives, the source says where that value comes from.",
        "machine",
        "json",
    )

    p = command(
        "sdof",
        "the SDOF twin's steady state: amplitude, phase, F_ver, F_rsf",
        "The thesis's closed forms (eqs. 2.5, 2.7, 2.9, 2.14) on the SDOF reduction of the machine;"
        " a machine with friction dampers is answered by the describing function. F_rsf < 0"
        " predicts sliding. The options below override single SDOF values of the reduction"
        " (--params thesis_2002 reduces to the thesis's Table 2.1).",
        "machine",
        "json",
    )
    p.add_argument("--speeds-rpm", default="100,180,600", help="comma-separated drum speeds, rpm")
    p.add_argument("--mass", type=real, help="suspended mass M, kg (default: the machine's)")
    p.add_argument("--stiffness", type=real, help="vertical stiffness k_eq, N/m (default: the machine's)")
    p.add_argument("--damping", type=real, help="viscous damping c_eq, N s/m (default: the machine's)")
    p.add_argument("--unbalance", type=real, help="unbalance m_u, kg m (default: the machine's)")
    p.add_argument(
        "--mu", dest="friction", type=real, help="floor friction coefficient (default: the machine's)"
    )
    p.add_argument("--machine-mass", type=real, help="whole machine mass, kg (default: the machine's)")

    p = command(
        "modes",
        "the suspension modes of the 3D machine, drum locked",
        "Frequencies, damping ratios and shapes of the linearised machine on its feet; the dry"
        " friction elements are linearised at a stroke (the describing function) or held stuck.",
        "machine",
        "json",
    )
    p.add_argument("--max-freq-hz", type=real, default=100.0, help="list modes up to this frequency, Hz")
    p.add_argument(
        "--stroke-m",
        type=real,
        help="stroke amplitude at which friction is linearised, m (default: the SDOF resonance stroke)",
    )
    p.add_argument(
        "--state",
        choices=("describing", "stuck"),
        default="describing",
        help="describing: every friction element linearised at --stroke-m; stuck: the friction"
        " dampers (and struts, side damper) held at their home length, the gasket linearised",
    )

    p = command(
        "spin",
        "hold the drum at one speed: the steady tub amplitude and the cabinet's walk",
        "The drum starts at the speed from rest; after --settle-s the tub's amplitude is measured"
        " over whole revolutions beside the SDOF twin's, and the cabinet's walk is reported after"
        " the settle, with the start transient (the kick of starting at full speed) apart. With"
        " neither a SCENARIO nor --params it spins the main job (experiments/walk_nominal.toml:"
        " its machine, load, floor and step); a SCENARIO gives its own; --params a bare"
        " parameter set, which carries its own load (thesis_2002*: the rated 0.7 kg m) and floor.",
        "json",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO",
        help="scenario file whose machine, load, floor and step spin (default: the main job's)",
    )
    _machine_or_scenario(p)
    p.add_argument("--speed-rpm", type=real, default=180.0, help="drum speed, rpm")
    p.add_argument("--settle-s", type=real, default=4.0, help="time before measuring, s")

    p = command(
        "check",
        "check the design rules: modes clear of plateaus, sliding margin, clearance, levels",
        "Each rule prints ok, WARN or FAIL with its value and limit; the command exits with code 1"
        " if one fails.",
        "json",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO",
        help="scenario file whose machine, load and program are checked (default: --params on the"
        " default program)",
    )
    _machine_or_scenario(p, "the default program experiments/programs/default_1000.toml")

    p = command(
        "estimate-unbalance",
        "estimate the unbalance from the speed ripple at 100 rpm",
        "The thesis's chapter 3 method: the drum's speed ripple at the distribution speed is read"
        " against a look-up table of simulated loads (cached on disk).",
        "machine",
        "json",
    )
    p.add_argument("--balanced-kg", type=real, default=3.0, help="balanced laundry mass, kg")
    p.add_argument("--unbalance-kg", type=real, default=0.8, help="unbalanced laundry mass, kg")
    p.add_argument("--table", help="look-up table cache file (default: runs/unbalance_table_<loads>.json)")
    p.add_argument("--workers", type=whole, default=2, help="processes that build the table")

    p = command(
        "mr-loop",
        "MR damper force loops under sinusoidal motion (thesis Fig. 4.7)",
        "The Spencer et al. (1997) MR damper model driven by x = X sin(2 pi f t) at each voltage;"
        " the loops are saved to mr_loops.npz and drawn.",
        "json",
    )
    p.add_argument(
        "--volts", default="0,0.75,1.5,2.25", help="comma-separated commanded voltages, 0 to 2.25 V"
    )
    p.add_argument("--freq-hz", type=real, default=2.5, help="stroke frequency f, Hz")
    p.add_argument("--amplitude-m", type=real, default=0.015, help="stroke amplitude X, m")
    p.add_argument(
        "--mr-model",
        choices=("spencer_1997", "washer_mr"),
        default="spencer_1997",
        help="MR damper parameter set",
    )
    p.add_argument("--out", default="runs/mr-loop", help="directory for mr_loops.npz and the figure")
    p.add_argument("--force", action="store_true", help="overwrite existing loops")

    p = command(
        "report",
        "a run's, sweep's or evaluation's results as a Markdown page with its figures",
        "Writes the results of a run directory (summary.json), a sweep directory (results.csv) or"
        " an evaluation directory (evaluate.csv) as index.md: its tables, the scenario as run,"
        " commit and library versions and the command that remakes it, with its figures. The"
        " docs' results pages are its output (docs/results/regenerate.sh).",
        "json",
    )
    p.add_argument("directory", metavar="RUN_OR_STUDY_DIR", help="a run, sweep or evaluation directory")
    p.add_argument(
        "--out", metavar="DIR", help="folder for index.md and the figures (default: RUN_OR_STUDY_DIR/report)"
    )

    # --- rigs
    p = command(
        "rig",
        "component rigs: one element of the machine measured alone",
        "Each rig names the value it measures beside the one the parameters specify.",
    )
    rigs = p.add_subparsers(dest="rig", required=True, parser_class=_Parser, metavar="RIG", title="rigs")

    def rig(name: str, summary: str, description: str) -> argparse.ArgumentParser:
        r = rigs.add_parser(
            name,
            help=summary,
            description=_fill(f"{summary[0].upper()}{summary[1:]}. {description}"),
            formatter_class=_Formatter,
            parents=[shared["machine"], shared["json"]],
        )
        return r

    r = rig("bumper", "the tub launched at a cabinet wall", "Restitution and peak force of the bumper pads.")
    r.add_argument("--speed-m-s", type=real, default=0.3, help="launch speed, m/s")
    r.add_argument("--wall", default="cabinet_back", choices=_walls(), help="wall struck")
    r = rig("bumper-static", "a static push of the bumper pads against a wall", "The pads' static stiffness.")
    r.add_argument("--force-n", type=real, default=500.0, help="push per pad, N")
    r = rig(
        "damper",
        "one damper stroked sinusoidally",
        "The force loop, the energy per cycle beside the law's, and the friction and damping read from it.",
    )
    r.add_argument("--damper", choices=_damper_kinds(), default="friction", help="damper kind")
    r.add_argument("--amplitude-m", type=real, default=0.01, help="stroke amplitude, m")
    r.add_argument("--freq-hz", type=real, default=2.5, help="stroke frequency, Hz")
    r.add_argument("--volts", type=real, default=0.0, help="commanded voltage of an mr or bingham damper, V")
    r = rig(
        "foot",
        "the machine on its feet: static stiffness and loss factor",
        "A static push and a dynamic one on the four feet, against the feet's specification.",
    )
    r.add_argument("--force-n", type=real, default=500.0, help="static push per foot, N")

    # --- tool checks
    p = command(
        "validate-sdof",
        "the 3D machine constrained to 1 DOF, then released, against eq. 2.5",
        "A ladder of configurations (vertical only, with rotation, the tub's 6 DOF, the free"
        " cabinet) at each speed: how far the 3D amplitude departs from the SDOF closed form.",
        "thesis machine",
        "json",
    )
    p.add_argument("--speeds-rpm", help="comma-separated drum speeds, rpm (default: 11 from 60 to 1400)")
    p.add_argument(
        "--configurations",
        help="comma-separated: vertical, vertical+rotation, tub_6dof, free_cabinet (default: all)",
    )

    p = command(
        "step-study",
        "convergence of the physics step: each step against one 4x finer",
        "The tub amplitude and the walk path at each step, and their change against the finer step.",
        "json",
    )
    _input_file(p, "scenario", "SCENARIO", "scenario file (default: experiments/step_study.toml)")
    p.add_argument("--steps-ms", default="1,0.5,0.25,0.125", help="comma-separated physics steps, ms")

    p = command(
        "bench",
        "the cost of the full simulation against the bare MuJoCo step",
        "Interleaved pairs of the same scenario with and without the force elements and controller.",
        "json",
    )
    p.add_argument("--repeats", type=whole, default=3, help="interleaved (full, bare) pairs")
    p.add_argument(
        "--quick", action="store_true", help="10 s of the scenario, no sweep or long run (a smoke test)"
    )
    p.add_argument(
        "--kinds", help="'all' or comma-separated controller kinds: the cost ratio of each, side by side"
    )

    parser.epilog = _grouped(summaries)
    return parser


def _grouped(summaries: dict[str, str]) -> str:
    """The top help's list of commands by topic (:data:`GROUPS`)."""
    width = max(map(len, summaries)) + 2
    lines = []
    for group, names in GROUPS.items():
        lines.append(f"{group}:")
        lines += [f"  {name:<{width}}{summaries[name]}" for name in names]
    lines.append("")
    lines.append("washsim3d COMMAND --help describes a command and its options.")
    return "\n".join(lines)


def _walls() -> tuple[str, ...]:
    from washsim3d.machine.names import WALLS

    return WALLS


def _damper_kinds() -> tuple[str, ...]:
    from washsim3d.machine.params import DAMPER_KINDS

    return DAMPER_KINDS
