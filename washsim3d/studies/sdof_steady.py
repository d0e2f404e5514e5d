"""``washsim3d sdof``: the SDOF twin's steady state (:func:`washsim3d.sdof.steady_state`: eqs.
2.5, 2.7, 2.9, 2.14) at a list of speeds, beside eq. 2.14 the dynamic sliding criterion
(``f_rsf_dynamic_n``), with the option that makes a closed form overflow named.

With ``--params`` the SDOF is that parameter set's reduction (``MachineParams.to_sdof``); a
machine with dry-friction dampers (eq. 2.1) is answered by the describing function
(the same :func:`washsim3d.sdof.steady_state`: c_eq = 4 F_C / (pi omega X) solved with X), its
rows flagged ``stuck`` where the unbalance cannot overcome the friction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from washsim3d import sdof
from washsim3d.errors import InputError
from washsim3d.machine.params import SdofParams

OPTIONS = {
    "mass": "--mass",
    "stiffness": "--stiffness",
    "damping": "--damping",
    "unbalance": "--unbalance",
    "friction": "--mu",
    "machine_mass": "--machine-mass",
}
"""SdofParams field -> the ``washsim3d sdof`` option that sets it."""


def steady_rows(
    speeds_rpm: list[float], given: dict[str, float], *, base: SdofParams | None = None
) -> list[dict[str, float]]:
    """One row per speed (m, rad, N) for the SDOF machine ``given`` (SdofParams fields; the
    thesis's Table 2.1, or ``base``, for the rest). InputError names the option at fault.
    A ``base`` with a Coulomb level (``damper_friction`` > 0) gives describing-function rows
    (:func:`friction_row`)."""
    try:
        p = SdofParams(**given) if base is None else dataclasses.replace(base, **given)
    except InputError as err:
        raise InputError(OPTIONS[err.field], err.value, err.allowed) from None
    if p.damper_friction > 0:
        return [_finite_friction_row(rpm, p, given) for rpm in speeds_rpm]
    rows = []
    for rpm in speeds_rpm:
        row = _row(rpm, p)
        if row is None:
            raise _overflow(rpm, given)
        rows.append(row)
    return rows


def _finite_friction_row(rpm: float, p: SdofParams, given: dict[str, float]) -> dict[str, float]:
    """:func:`friction_row`, refused with the option at fault where it overflows (an absurd
    speed or value: the describing function's fixed point has no finite answer there)."""
    try:
        with np.errstate(divide="ignore", over="raise", invalid="ignore"):
            row = friction_row(rpm, p)
    except (OverflowError, FloatingPointError):
        row = None
    numbers = [v for v in (row or {}).values() if isinstance(v, float)]
    if row is None or not all(math.isfinite(v) for v in numbers):
        field = "--speeds-rpm" if not given else ", ".join(OPTIONS[f] for f in given) + " or --speeds-rpm"
        raise InputError(
            field,
            rpm if not given else list(given.values()),
            f"values whose steady state at {rpm:g} rpm is finite",
        )
    return row


def friction_row(rpm: float, p: SdofParams) -> dict[str, float]:
    """The describing-function steady state at ``rpm`` (m, rad, N; :func:`washsim3d.sdof.steady_state`):
    eq. 2.5 / 2.7 / 2.9 with c_eq(omega, X) in place of c, eq. 2.14 with that F_ver; ``stuck``
    True where no continuous motion exists (X = 0, the unbalance force m_u omega^2 reaches
    the base whole)."""
    s = sdof.steady_state(rpm * sdof.RPM, p)
    return {
        "speed_rpm": rpm,
        "amplitude_m": s.amplitude_m,
        "phase_rad": s.phase_rad,
        "f_ver_n": s.f_ver_n,
        "f_rsf_n": s.f_rsf_n,
        "f_rsf_dynamic_n": s.f_rsf_dynamic_n,
        "equivalent_damping_ns_per_m": None if s.stuck else s.equivalent_damping_ns_per_m,
        "stuck": s.stuck,
    }


def table(rows: list[dict[str, float]]) -> list[str]:
    """The lines ``washsim3d sdof`` prints (mm, rad, N)."""
    if rows and "stuck" in rows[0]:
        lines = [
            "describing function (friction dampers, eq. 2.1)",
            f"{'rpm':>8} {'X [mm]':>9} {'phase':>7} {'F_ver [N]':>10} {'F_rsf [N]':>10} {'dynamic':>10}"
            f" {'c_eq [N s/m]':>13}",
        ]
        return lines + [
            f"{r['speed_rpm']:8.1f} {r['amplitude_m'] * 1e3:9.3f} {r['phase_rad']:7.3f} "
            f"{r['f_ver_n']:10.1f} {r['f_rsf_n']:10.1f} {r['f_rsf_dynamic_n']:10.1f} "
            + (f"{r['equivalent_damping_ns_per_m']:13.1f}" if not r["stuck"] else f"{'stuck':>13}")
            for r in rows
        ]
    lines = [f"{'rpm':>8} {'X [mm]':>9} {'phase':>7} {'F_ver [N]':>10} {'F_rsf [N]':>10} {'dynamic':>10}"]
    return lines + [
        f"{r['speed_rpm']:8.1f} {r['amplitude_m'] * 1e3:9.3f} {r['phase_rad']:7.3f} "
        f"{r['f_ver_n']:10.1f} {r['f_rsf_n']:10.1f} {r['f_rsf_dynamic_n']:10.1f}"
        for r in rows
    ]


def _row(rpm: float, p: SdofParams) -> dict[str, float] | None:
    """The steady state at ``rpm`` (m, rad, N; :func:`washsim3d.sdof.steady_state`); None
    where a closed form overflows."""
    try:
        with np.errstate(divide="ignore", over="raise", invalid="ignore"):
            s = sdof.steady_state(rpm * sdof.RPM, p)
    except (OverflowError, FloatingPointError):  # a float overflow (a bug elsewhere still crashes: exit 1)
        return None
    row = {
        "speed_rpm": rpm,
        "amplitude_m": float(s.amplitude_m),
        "phase_rad": float(s.phase_rad),
        "f_ver_n": float(s.f_ver_n),
        "f_rsf_n": float(s.f_rsf_n),
        "f_rsf_dynamic_n": float(s.f_rsf_dynamic_n),
    }
    return row if all(math.isfinite(v) for v in row.values()) else None


def _overflow(rpm: float, given: dict[str, float]) -> InputError:
    """The error naming the option that makes the steady state at ``rpm`` overflow: the
    speed if the thesis values overflow there too, else the one option that does alone."""
    allowed = f"a value whose steady state at {rpm:g} rpm is a finite number"
    if _row(rpm, SdofParams()) is None:
        return InputError("--speeds-rpm", rpm, "speeds whose steady state is a finite number")
    alone = [f for f, v in given.items() if _row(rpm, SdofParams(**{f: v})) is None]
    culprits = alone if len(alone) == 1 else list(given)
    values = [given[f] for f in culprits]
    return InputError(
        ", ".join(OPTIONS[f] for f in culprits), values[0] if len(values) == 1 else values, allowed
    )
