"""``washsim3d check``: the design rules an appliance engineer holds a suspension to, one row
per rule (``rule``, ``ok``, ``value``, ``limit``, ``unit``, ``detail``, and ``warning``), each
naming its source.

The machine and the program come from a scenario (its ``[machine]`` params and ``set``, its
``[load]``, its program's plateau speeds) or from a parameter set with the default program
(:data:`DEFAULT_PROGRAM`). The rules are judged at the **rated maximum unbalance**
``load.rated_unbalance`` (thesis: 0.7 kg m, "the maximum unbalanced mass of 3.5 kg ... at a
radius of 0.2 m"), not at the load a run spins:

- ``modes clear of plateaus``: every suspension mode with zeta < :data:`MODE_ZETA`, in the
  dampers' ``describing`` state (at the resonance stroke of the rated unbalance) and their
  ``stuck`` state (:func:`washsim3d.studies.modes.modes`), at least :data:`MODE_SEPARATION`
  (20 %) away from each plateau speed; one row per state and plateau, naming the nearest
  offending mode. The cabinet's modes on its rubber feet are included (the modal model
  locks the bumper pads only, not the feet's pads).
- ``sliding margin``: the SDOF twin (:func:`washsim3d.sdof.steady_state`: the describing
  function for friction dampers) F_rsf >= :data:`SLIDING_MARGIN_N` at every plateau, by
  eq. 2.14 and by the dynamic criterion; one row per plateau and criterion.
- ``clearance``: the twin's worst amplitude over every speed up to the program's top one
  (the ramp passes the resonance), plus :data:`CLEARANCE_MARGIN_M`, within each wall's free
  clearance (:func:`washsim3d.machine.geometry.bumper_free_clearance`, smallest per wall).
- component levels, warnings (``ok`` stays True, ``warning`` True where outside): friction
  per damper (or friction strut, side damper) within :data:`DAMPER_FRICTION_RANGE_N`, machine mass within
  :data:`MACHINE_MASS_RANGE_KG`, the bounce mode within 2 % of sqrt(k_eq / M).

Exit status (``cli``): 0 when every rule holds, 1 when one fails; warnings do not fail.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from washsim3d import sdof
from washsim3d.errors import InputError
from washsim3d.inputs.programs import Program, load_program
from washsim3d.machine import names
from washsim3d.machine.geometry import bumper_free_clearance
from washsim3d.machine.params import MachineParams
from washsim3d.studies import modes as modal

DEFAULT_PROGRAM = Path(__file__).resolve().parents[2] / "experiments" / "programs" / "default_1000.toml"
"""The program whose plateaus ``check --params`` judges (the main job's)."""

MODE_ZETA = 0.2
"""Modes damped below this ratio count (issue 22; a heavier-damped mode has a resonance peak
of at most 1 / (2 zeta) = 2.5 and no sharp one to sit on)."""

MODE_SEPARATION = 0.2
"""|f 60 - rpm| / rpm: how far (fraction of the plateau speed) a lightly damped mode must lie
from a plateau. Sources: thesis section 3.2 ("100 rpm is the reliable spinning cycle since 100
rpm is well beyond the natural frequency", seed l. 574); US 8,499,392 (unbalance detection
between two speeds with "no resonance ... between" them); US 8,695,381 (a band of about 75 rpm
either side of each resonance avoided, i.e. 75 % at 100 rpm: 20 % is the milder rule)."""

SLIDING_MARGIN_N = 50.0
"""N: Tuerkay and Taspinar's (1995) design margin F_rsf >= 50 N, quoted in the thesis section
2.5 ("a safety margin of 50 N (F_rsf >= 50N) was included in their constraint equation",
seed l. 316), against wear, heat and a changed friction coefficient."""

CLEARANCE_MARGIN_M = 0.005
"""m added to the twin's worst amplitude before it is held against a clearance: the static
sag of the rated 3.5 kg of wet laundry on k_eq (3.5 x 9.81 / 16000 = 2.1 mm, the tub sits
lower loaded than at home) plus 3 mm, about 13 % of the thesis's 22.8 mm peak: what the
free 3D tub exceeds the SDOF by through the resonance (validate-sdof, free cabinet at 140-155
rpm, +13 to +40 %; docs/topics/validation.md)."""

DAMPER_FRICTION_RANGE_N = (44.0, 150.0)
"""N per damper (warning): Tuerkay et al. 1995's 44 N struts; 100 N per damper on a production
Indesit/Ariston machine (a term paper summarising Spelta et al. 2008); CN107636222B's
5-150 N operating range (its upper end)."""

MACHINE_MASS_RANGE_KG = (70.0, 85.0)
"""kg (warning): the thesis's 77 kg machine (eq. 2.11, its pull test) within +-10 %: the walk
margin mu W scales with the mass, so a machine outside it no longer answers the thesis's
walk numbers (Papadopoulos & Papadimitriou 2001: passive means fail below about 50 kg)."""

BOUNCE_TOLERANCE = 0.02
"""Bounce mode against sqrt(k_eq / M) (thesis Table 2.1, warning): within 2 %."""

_MODES_SOURCE = (
    "thesis section 3.2 (100 rpm 'well beyond the natural frequency'); US 8,499,392 (no resonance"
    " between the unbalance-detection speeds); US 8,695,381 (a band of about +-75 rpm avoided)"
)
_SLIDING_SOURCE = "Tuerkay & Taspinar 1995, F_rsf >= 50 N (thesis section 2.5, seed l. 316)"


@dataclasses.dataclass(frozen=True)
class Plateau:
    """A speed the program holds: ``kind`` tumble / distribution / spin, ``speed_rpm``."""

    kind: str
    speed_rpm: float


def plateaus(program: Program) -> list[Plateau]:
    """The program's plateau speeds, each once: tumble segments, hold segments (the fastest
    the spin, the others distribution), ascending; ramps and the coast are passed through."""
    holds = [s.speed_rpm for s in program.segments if s.kind == "hold" and s.speed_rpm > 0]
    top = max(holds, default=None)
    found: dict[float, str] = {}
    for seg in program.segments:
        if seg.kind == "tumble" and seg.speed_rpm > 0:
            found.setdefault(abs(seg.speed_rpm), "tumble")
        elif seg.kind == "hold" and seg.speed_rpm > 0:
            found.setdefault(seg.speed_rpm, "spin" if seg.speed_rpm == top else "distribution")
    return [Plateau(kind, rpm) for rpm, kind in sorted(found.items())]


def rated(params: MachineParams) -> MachineParams:
    """The machine loaded with its rated maximum unbalance (``load.rated_unbalance`` at the
    load's radius), out of the same load: the extra unbalance mass is taken from the balanced
    laundry as far as it goes (a scenario's 7 kg balanced + 1 kg lump is rated as 4.5 + 3.5
    kg, the thesis's 61 kg suspended mass, not as 10.5 kg of laundry)."""
    load = params.load
    if load.unbalance_radius <= 0:
        raise InputError(
            "load.unbalance_radius", load.unbalance_radius, "a radius > 0 m (the rated unbalance sits there)"
        )
    mass = load.rated_unbalance / load.unbalance_radius
    balanced = max(load.carried_mass - mass, 0.0)
    # the rated load is a point unbalance, whatever the scenario's model (a laundry load's
    # unbalance is an outcome, not a design value)
    load = dataclasses.replace(load, model="point", unbalance_mass=mass, balanced_mass=balanced)
    return dataclasses.replace(params, load=load)


def _row(
    rule: str, ok: bool, value: Any, limit: Any, unit: str, detail: str, *, warning: bool = False
) -> dict[str, Any]:
    return {
        "rule": rule,
        "ok": bool(ok),
        "value": value,
        "limit": limit,
        "unit": unit,
        "detail": detail,
        "warning": warning,
    }


def _compiles(params: MachineParams) -> None:
    """Raise an InputError naming the machine where MuJoCo refuses to compile it (its own
    InputErrors, a named field, pass through)."""
    from washsim3d.machine.model import build_model

    try:
        build_model(params)
    except InputError:  # a named field already (an InputError is a ValueError too)
        raise
    except ValueError as err:  # MuJoCo's compiler: one line, the machine named
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise InputError("machine", params.name, f"a machine MuJoCo compiles (it says: {first})") from None


def mode_rules(params: MachineParams, stops: list[Plateau]) -> list[dict[str, Any]]:
    """One row per state and plateau: the nearest mode with zeta < MODE_ZETA, its relative
    distance |f 60 - rpm| / rpm against MODE_SEPARATION."""
    stroke = modal.resonance_stroke(params)
    # modes up to 1.5 x the top plateau (60 Hz at least): every mode within 20 % of one counts
    top_hz = max(60.0, 1.5 * max(s.speed_rpm for s in stops) / 60.0)
    rows = []
    for state in modal.STATES:
        found = modal.modes(params, stroke_m=stroke, state=state, max_freq_hz=top_hz)
        light = [m for m in found if m.damping_ratio < MODE_ZETA]
        for stop in stops:
            where = f"{state} state (friction at X_s = {stroke * 1e3:.2f} mm)"
            rule = f"modes clear of plateaus: {state}, {stop.kind} {stop.speed_rpm:g} rpm"
            if not light:
                rows.append(
                    _row(
                        rule,
                        True,
                        None,
                        MODE_SEPARATION,
                        "1",
                        f"no mode with zeta < {MODE_ZETA:g} ({where}); {_MODES_SOURCE}",
                    )
                )
                continue
            nearest = min(light, key=lambda m: abs(m.freq_hz * 60 - stop.speed_rpm))
            distance = abs(nearest.freq_hz * 60 - stop.speed_rpm) / stop.speed_rpm
            ok = distance >= MODE_SEPARATION
            detail = (
                f"nearest mode with zeta < {MODE_ZETA:g}: {nearest.freq_hz:.3f} Hz ="
                f" {nearest.freq_hz * 60:.1f} rpm,"
                f" zeta {nearest.damping_ratio:.3f}, {nearest.label} ({where});"
                f" |f 60 - rpm| / rpm >= {MODE_SEPARATION:g}; {_MODES_SOURCE}"
            )
            rows.append(_row(rule, ok, distance, MODE_SEPARATION, "1", detail))
    return rows


def sliding_rules(params: MachineParams, stops: list[Plateau]) -> list[dict[str, Any]]:
    """One row per plateau and criterion (eq. 2.14, dynamic): the twin's F_rsf at the rated
    unbalance against SLIDING_MARGIN_N."""
    p = params.to_sdof()
    twin = "describing function" if p.damper_friction > 0 else "eqs. 2.5-2.14"
    rows = []
    for stop in stops:
        s = sdof.steady_state(stop.speed_rpm * sdof.RPM, p)
        for criterion, value in (("eq. 2.14", s.f_rsf_n), ("dynamic", s.f_rsf_dynamic_n)):
            detail = (
                f"SDOF twin ({twin}) at m_u = {p.unbalance:.3g} kg m (rated), mu = {p.friction:g}:"
                f" F_ver {float(s.f_ver_n):.1f} N{', stuck' if s.stuck else ''}; {_SLIDING_SOURCE}"
            )
            rows.append(
                _row(
                    f"sliding margin ({criterion}): {stop.kind} {stop.speed_rpm:g} rpm",
                    float(value) >= SLIDING_MARGIN_N,
                    float(value),
                    SLIDING_MARGIN_N,
                    "N",
                    detail,
                )
            )
    return rows


def worst_amplitude(p: sdof.SdofParams, top_rpm: float) -> tuple[float, float]:
    """The twin's largest steady amplitude (m) over 1 rpm steps up to ``top_rpm`` (with the
    undamped natural frequency, where a lightly damped peak sits, added), and its speed."""
    grid = np.union1d(np.arange(1.0, top_rpm + 1.0, 1.0), [p.natural_frequency / sdof.RPM])
    grid = grid[grid <= max(top_rpm, 1.0)]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x = np.atleast_1d(sdof.steady_state(grid * sdof.RPM, p).amplitude_m)
    i = int(np.nanargmax(x))
    return float(x[i]), float(grid[i])


def clearance_rules(params: MachineParams, stops: list[Plateau]) -> list[dict[str, Any]]:
    """One row per cabinet wall: the twin's worst amplitude + CLEARANCE_MARGIN_M against the
    smallest free clearance of the bumpers facing that wall."""
    p = params.to_sdof()
    top = max((s.speed_rpm for s in stops), default=p.natural_frequency / sdof.RPM)
    amplitude, at_rpm = worst_amplitude(p, top)
    need = amplitude + CLEARANCE_MARGIN_M
    gaps: dict[str, float] = {}
    for bumper, gap in bumper_free_clearance(params).items():
        wall = names.bumper_wall(bumper)
        gaps[wall] = min(gap, gaps.get(wall, math.inf))
    twin = "describing function" if p.damper_friction > 0 else "eq. 2.5"
    rows = []
    for wall, gap in sorted(gaps.items(), key=lambda item: item[1]):
        detail = (
            f"SDOF twin ({twin}) worst amplitude {amplitude * 1e3:.2f} mm at {at_rpm:.0f} rpm, m_u ="
            f" {p.unbalance:.3g} kg m (rated), + {CLEARANCE_MARGIN_M * 1e3:g} mm margin (laundry sag 2.1 mm +"
            f" the 3D tub's excess over the SDOF through resonance); free clearance {gap * 1e3:.1f} mm"
            " (machine/geometry.py bumper_free_clearance); issue 22, thesis Table 2.1 rated unbalance"
        )
        rows.append(_row(f"clearance: {wall}", need <= gap, need, gap, "m", detail))
    return rows


def level_rules(params: MachineParams) -> list[dict[str, Any]]:
    """The component levels, as warnings (``ok`` True, ``warning`` True where outside)."""
    s = params.suspension
    rows = []
    low, high = DAMPER_FRICTION_RANGE_N
    # the friction dampers: the damper pair (thesis eq. 2.1), else turkay_1995's friction
    # struts and side damper (each element's own Coulomb level)
    elements = {}
    if s.damper_kind == "friction":
        elements["damper"] = s.damper_friction
    if s.spring_friction > 0:
        elements["friction strut"] = s.spring_friction
    if s.side_damper_friction > 0:
        elements["side damper"] = s.side_damper_friction
    source = (
        "Tuerkay 1995 44 N; 100 N per damper on a production Indesit/Ariston machine"
        " (term paper summarising Spelta et al. 2008); CN107636222B 5-150 N operating range"
    )
    for element, level in elements.items():
        inside = low <= level <= high
        rows.append(
            _row(
                f"level: friction per {element}",
                True,
                float(level),
                [low, high],
                "N",
                ("" if inside else "WARNING: outside the published range; ") + source,
                warning=not inside,
            )
        )
    if not elements:
        rows.append(
            _row(
                "level: friction per damper",
                True,
                None,
                [low, high],
                "N",
                f"not applicable: {s.damper_kind} dampers, no friction element; {source}",
            )
        )
    low, high = MACHINE_MASS_RANGE_KG
    mass = float(params.machine_mass)
    inside = low <= mass <= high
    rows.append(
        _row(
            "level: machine mass",
            True,
            mass,
            [low, high],
            "kg",
            ("" if inside else "WARNING: outside the range; ")
            + "thesis 77 kg (eq. 2.11, pull test) +-10 %: mu W scales with it",
            warning=not inside,
        )
    )
    p = params.to_sdof()
    target = p.natural_frequency / (2 * math.pi)
    try:
        bounce = modal.vertical_bounce(modal.modes(params, state="describing")).freq_hz
    except LookupError:
        bounce = None
    error = None if bounce is None else bounce / target - 1.0
    inside = error is not None and abs(error) <= BOUNCE_TOLERANCE
    rows.append(
        _row(
            "level: bounce frequency",
            True,
            error,
            BOUNCE_TOLERANCE,
            "1",
            ("" if inside else "WARNING: ")
            + (
                f"bounce mode {bounce:.3f} Hz against sqrt(k_eq / M) / 2 pi = {target:.3f} Hz"
                if bounce is not None
                else f"no mode dominated by the tub's vertical motion (sqrt(k_eq / M) / 2 pi = {target:.3f}"
                " Hz)"
            )
            + "; thesis Table 2.1 (k_eq 16000 N/m, M 61 kg), describing state",
            warning=not inside,
        )
    )
    return rows


def check(params: MachineParams, program: Program) -> list[dict[str, Any]]:
    """Every rule's row for the machine ``params`` on ``program`` (the rules at its rated
    unbalance). InputError where the machine does not build (one line, the field named)."""
    _compiles(params)
    stops = plateaus(program)
    if not stops:
        raise InputError("program", program.name, "a program with a tumble or hold segment (a plateau speed)")
    machine = rated(params)
    return [
        *mode_rules(machine, stops),
        *sliding_rules(machine, stops),
        *clearance_rules(machine, stops),
        *level_rules(machine),
    ]


def passed(rows: list[dict[str, Any]]) -> bool:
    """Whether every rule holds (warnings do not fail)."""
    return all(r["ok"] for r in rows)


def _value(row: dict[str, Any]) -> str:
    value, unit = row["value"], row["unit"]
    if value is None:
        return "-"
    if unit == "m":
        return f"{value * 1e3:.2f} mm"
    if unit == "1":
        return f"{value * 100:+.1f} %" if row["rule"].startswith("level") else f"{value * 100:.1f} %"
    return f"{value:.1f} {unit}"


def _limit(row: dict[str, Any]) -> str:
    limit, unit = row["limit"], row["unit"]
    if isinstance(limit, list):
        return f"{limit[0]:g}-{limit[1]:g} {unit}"
    if unit == "m":
        return f"<= {limit * 1e3:.1f} mm"
    if unit == "1":
        return f"{'|.| <= ' if row['rule'].startswith('level') else '>= '}{limit * 100:g} %"
    return f">= {limit:g} {unit}"


def table(rows: list[dict[str, Any]], *, params: MachineParams, program: Program) -> list[str]:
    """The lines ``washsim3d check`` prints: one per rule (status, rule, value, limit) with
    its detail below it, then the verdict."""
    head = (
        f"design-rule check: {params.name}, program {program.name}, rated unbalance"
        f" {params.load.rated_unbalance:g} kg m, mu = {params.floor.friction:g}"
    )
    lines = [head, f"{'':4} {'rule':58} {'value':>11} {'limit':>14}"]
    for r in rows:
        status = "ok" if r["ok"] and not r["warning"] else ("WARN" if r["ok"] else "FAIL")
        lines.append(f"{status:4} {r['rule']:58} {_value(r):>11} {_limit(r):>14}")
        lines.append(f"{'':4}   {r['detail']}")
    failed = [r for r in rows if not r["ok"]]
    warned = [r for r in rows if r["warning"]]
    lines.append(
        ("every rule holds" if not failed else f"{len(failed)} rule(s) fail")
        + (f"; {len(warned)} warning(s)" if warned else "")
    )
    return lines


def machine_and_program(
    scenario: str | None, params_name: str | None, changes: dict[str, Any]
) -> tuple[MachineParams, Program]:
    """The machine and program ``check`` judges: the scenario's (``changes`` applied to its
    machine) or the parameter set's with :data:`DEFAULT_PROGRAM`."""
    from washsim3d.machine.parameter_sets import parameter_set
    from washsim3d.quantities import override

    if scenario is not None:
        from washsim3d.inputs.scenario import load_scenario

        if params_name is not None:
            raise InputError("--params", params_name, "either a SCENARIO or --params, not both")
        loaded = load_scenario(scenario)
        return override(loaded.params, changes), loaded.program
    if params_name is None:
        raise InputError("SCENARIO", None, "a scenario file, or --params with a parameter set")
    try:
        params = parameter_set(params_name)
    except InputError as err:
        raise InputError("--params", err.value, err.allowed) from None
    return override(params, changes), load_program(DEFAULT_PROGRAM)
