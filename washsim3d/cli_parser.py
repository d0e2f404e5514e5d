"""The ``washsim3d`` argument parser (every command, its options and their defaults) and the
parsing of option values: number lists, ``--params`` with ``--set PATH=VALUE``.

Each command's ``run`` default names its ``cmd_<name>`` function in :mod:`washsim3d.cli`.
"""

from __future__ import annotations

import argparse
import math
import re
from typing import Any, NoReturn

from washsim3d.errors import InputError
from washsim3d.machine.parameter_sets import parameter_set
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import override

EXIT_INPUT = 2
DESCRIPTION = "The ``washsim3d`` command line. Stable: users' scripts call it; ``--json`` for machines."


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
    """The parameter set named by --params with the --set PATH=VALUE overrides applied."""
    try:
        params = parameter_set(args.params)
    except InputError as err:
        raise InputError("--params", err.value, err.allowed) from None
    return override(params, set_changes(args.set))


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


def _add_machine_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", default="thesis_2002", help="parameter set (default thesis_2002)")
    parser.add_argument(
        "--set", action="append", metavar="PATH=VALUE", help="override a parameter, e.g. floor.friction=0.3"
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="washsim3d", description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("sdof", help="thesis SDOF steady state: amplitude, phase, F_ver, F_rsf")
    p.add_argument("--speeds-rpm", default="100,180,600", help="comma-separated drum speeds, rpm")
    p.add_argument("--mass", type=real, help="suspended mass M, kg (61)")
    p.add_argument("--stiffness", type=real, help="k_eq, N/m (16000)")
    p.add_argument("--damping", type=real, help="c_eq, N s/m (515)")
    p.add_argument("--unbalance", type=real, help="m_u, kg m (0.7)")
    p.add_argument("--mu", dest="friction", type=real, help="floor friction (0.4)")
    p.add_argument("--machine-mass", type=real, help="whole machine, kg (77)")
    p.add_argument(
        "--params", help="reduce this parameter set instead (friction dampers: describing function)"
    )
    p.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a --params parameter")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="sdof")

    p = sub.add_parser("modes", help="suspension modes of the 3D machine (drum locked)")
    _add_machine_options(p)
    p.add_argument("--max-freq-hz", type=real, default=100.0)
    p.add_argument(
        "--stroke-m",
        type=real,
        help="stroke amplitude at which friction is linearised, m (default: the SDOF resonance stroke)",
    )
    p.add_argument(
        "--state",
        choices=("describing", "stuck"),
        default="describing",
        help="describing: every friction element linearised at --stroke-m (default); stuck: the"
        " friction dampers (and struts, side damper) held at their home length, the gasket linearised",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="modes")

    p = sub.add_parser(
        "check",
        help="design rules (modes clear of plateaus, sliding margin, clearance, levels): exit 1 if one fails",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        metavar="SCENARIO",
        help="scenario file (experiments/*.toml): its machine, load and program; else --params",
    )
    p.add_argument(
        "--params",
        help="parameter set to check on the default program experiments/programs/default_1000.toml"
        " (instead of a SCENARIO)",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="PATH=VALUE",
        help="override a machine parameter, e.g. load.rated_unbalance=0.5 or cabinet.width=0.65",
    )
    p.add_argument(
        "--json", action="store_true", help="the rows as JSON (rule, ok, value, limit, unit, detail, warning)"
    )
    p.set_defaults(run="check")

    p = sub.add_parser("validate-sdof", help="3D machine constrained to 1 DOF (and released) vs eq. 2.5")
    _add_machine_options(p)
    p.add_argument("--speeds-rpm", help="comma-separated drum speeds, rpm (default: 11 from 60 to 1400)")
    p.add_argument(
        "--configurations", help="comma-separated: vertical, vertical+rotation, tub_6dof, free_cabinet"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="validate_sdof")

    p = sub.add_parser("spin", help="hold the drum at one speed: steady tub amplitude and cabinet walk")
    _add_machine_options(p)
    p.add_argument("--speed-rpm", type=real, default=180.0)
    p.add_argument("--settle-s", type=real, default=4.0, help="time before measuring, s")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="spin")

    p = sub.add_parser("run", help="run a scenario file headless and write its run directory")
    p.add_argument("scenario", help="scenario TOML file (experiments/*.toml)")
    p.add_argument("--out", help="run directory (default runs/<scenario name>)")
    p.add_argument("--force", action="store_true", help="overwrite a finished run directory")
    p.add_argument("--json", action="store_true", help="print summary.json instead of the table")
    p.add_argument(
        "--view",
        action="store_true",
        help="stream the run to a spawned Rerun viewer while it goes (recording.rrd is written as without)",
    )
    p.set_defaults(run="run")

    p = sub.add_parser("sweep", help="run a grid of scenarios (resumable) into one results table")
    p.add_argument("sweep", help="sweep TOML file (experiments/*_sweep.toml)")
    p.add_argument("--out", help="directory (default runs/<sweep name>)")
    p.add_argument("--workers", type=whole, help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (needs the 'dask' extra)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="sweep")

    p = sub.add_parser("evaluate", help="controllers on every case of an ensemble: median, p90 walk and more")
    p.add_argument("--controllers", default="passive", help="comma-separated kinds and controller TOML files")
    p.add_argument(
        "--reference",
        default="passive",
        help="kind or controller file every other controller is paired against (default passive; run too)",
    )
    p.add_argument("--ensemble", required=True, help="ensemble TOML file (experiments/ensembles/*.toml)")
    p.add_argument("--seed", type=whole, help="redraw the ensemble with this seed (default: the file's)")
    p.add_argument(
        "--cases",
        type=cases_or_auto,
        help="the first N cases (default: the file's count), or auto: seeded batches until every"
        " controller's paired p90-walk interval excludes zero or is narrower than --resolution-mm",
    )
    p.add_argument("--batch", type=whole, default=8, help="--cases auto: cases per batch (8)")
    p.add_argument("--max-cases", type=whole, default=128, help="--cases auto: at most this many cases (128)")
    p.add_argument(
        "--resolution-mm",
        type=real,
        default=5.0,
        help="--cases auto: interval half-width that is enough (5 mm)",
    )
    p.add_argument("--out", help="directory (default runs/evaluate_<ensemble>_s<seed>)")
    p.add_argument("--workers", type=whole, help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (needs the 'dask' extra)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="evaluate")

    p = sub.add_parser("design", help="optimise a controller's parameters on a training ensemble (optuna)")
    p.add_argument("spec", help="design TOML file (experiments/designs/*.toml)")
    p.add_argument("--out", help="directory (default runs/design_<name>)")
    p.add_argument("--trials", type=whole, help="total trials (default: the file's); a rerun continues")
    p.add_argument("--workers", type=whole, help="local processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (needs the 'dask' extra)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="design")

    p = sub.add_parser("compare-controllers", help="every controller through one spin program, 3D and SDOF")
    _add_machine_options(p)
    p.add_argument("--scenario", help="scenario file: its machine and program (default: thesis_2002 spin)")
    p.add_argument("--controllers", help="comma-separated subset (default: all)")
    p.add_argument("--models", default="3d,sdof", help="3d, sdof or both (default)")
    p.add_argument("--volts", type=real, default=0.3, help="voltage of mr_constant (thesis 5.1: 0.3 V)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="compare_controllers")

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
    p.set_defaults(run="figures")

    p = sub.add_parser("bench", help="cost of the full simulation vs the bare MuJoCo step, side by side")
    p.add_argument("--repeats", type=whole, default=3, help="interleaved (full, bare) pairs (default 3)")
    p.add_argument("--quick", action="store_true", help="10 s of the scenario, no sweep or long run (smoke)")
    p.add_argument(
        "--kinds", help="'all' or kinds (comma-separated): the ratio of each controller kind, side by side"
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="bench")

    p = sub.add_parser("step-study", help="convergence of the physics step: each step vs 4x finer")
    p.add_argument("--scenario", default="experiments/step_study.toml", help="scenario file")
    p.add_argument("--steps-ms", default="1,0.5,0.25,0.125", help="comma-separated physics steps, ms")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="step_study")

    p = sub.add_parser(
        "rig", help="component rigs: the tub launched at a wall (bumper), a static push, a damper, feet"
    )
    p.add_argument("rig", choices=("bumper", "bumper-static", "damper", "foot"))
    p.add_argument("--kind", default="friction", help="damper rig: viscous, friction, mr or bingham")
    p.add_argument("--amplitude-m", type=real, default=0.01, help="damper stroke amplitude, m (0.01)")
    p.add_argument("--freq-hz", type=real, default=2.5, help="damper stroke frequency, Hz (2.5)")
    p.add_argument("--volts", type=real, default=0.0, help="damper rig: mr/bingham command, V (0)")
    p.add_argument("--speed-m-s", type=real, default=0.3, help="launch speed, m/s (default 0.3)")
    p.add_argument("--wall", default="cabinet_back", help="wall struck (default cabinet_back)")
    p.add_argument("--force-n", type=real, default=500.0, help="static push per pad or foot, N (default 500)")
    _add_machine_options(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="rig")

    p = sub.add_parser("export", help="a run's signals or a sweep's table as .mat, .csv or .parquet")
    p.add_argument("run_dir", help="a run directory (trajectory.npz) or a sweep directory (results.csv)")
    p.add_argument("--format", dest="fmt", required=True, help="mat | csv | parquet")
    p.add_argument("--out", default=None, help="folder for the files (default: RUN_DIR)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="export")

    p = sub.add_parser("view", help="open a run's recording in the Rerun viewer")
    p.add_argument("run_dir")
    p.set_defaults(run="view")

    p = sub.add_parser("mr-loop", help="MR damper force loops under sinusoidal motion (thesis Fig. 4.7)")
    p.add_argument("--volts", default="0,0.75,1.5,2.25", help="comma-separated commanded voltages, 0-2.25 V")
    p.add_argument("--freq-hz", type=real, default=2.5)
    p.add_argument("--amplitude-m", type=real, default=0.015)
    p.add_argument("--params", default="spencer_1997", help="spencer_1997 or washer_mr")
    p.add_argument("--out", default="runs/mr-loop", help="directory for mr_loops.npz and the figure")
    p.add_argument("--force", action="store_true", help="overwrite existing loops")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="mr_loop")

    p = sub.add_parser("estimate-unbalance", help="unbalance from the 100 rpm speed ripple (thesis ch. 3)")
    _add_machine_options(p)
    p.add_argument("--balanced-kg", type=real, default=3.0)
    p.add_argument("--unbalance-kg", type=real, default=0.8)
    p.add_argument("--table", help="look-up table cache file (default runs/unbalance_table_<loads>.json)")
    p.add_argument("--workers", type=whole, default=2, help="processes for the table (default 2)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run="estimate_unbalance")

    p = sub.add_parser(
        "report",
        help="a run's, sweep's or evaluation's results as a Markdown page with its figures",
        description="Write the results of a run directory (summary.json), a sweep directory"
        " (results.csv) or an evaluation directory (evaluate.csv) as a Markdown page (index.md:"
        " tables, the scenario as run, commit and library versions, the command that remakes it)"
        " with its figures. The docs' results pages are its output (docs/results/regenerate.sh).",
    )
    p.add_argument("directory", metavar="RUN_OR_STUDY_DIR", help="a run, sweep or evaluation directory")
    p.add_argument(
        "--out", metavar="DIR", help="folder for index.md and the figures (default RUN_OR_STUDY_DIR/report)"
    )
    p.add_argument("--json", action="store_true", help="print {kind, page, figures} as JSON")
    p.set_defaults(run="report")
    return parser
