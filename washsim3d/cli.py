"""The ``washsim3d`` command line. Stable: users' scripts call it; ``--json`` for machines.

Bad input exits with code 2 and one line that names the field, the value and what is
allowed; a diverging simulation exits with code 3 and says when and why.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from washsim3d.errors import InputError, SimulationDiverged
from washsim3d.params import MachineParams, SdofParams, override, parameter_set

EXIT_INPUT = 2
EXIT_DIVERGED = 3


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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except InputError as err:
        print(f"washsim3d: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except SimulationDiverged as err:
        print(f"washsim3d: {err}", file=sys.stderr)
        return EXIT_DIVERGED
    return 0


if __name__ == "__main__":
    sys.exit(main())
