"""Controllers judged on an ensemble: every controller on every case, through the sweep executor.

``washsim3d evaluate --controllers A,B,... --ensemble FILE`` makes one run per (controller,
case): the case's scenario (washsim3d.inputs.ensemble) with the controller's ``[controller]``
table, run by washsim3d.studies.sweep's executor (local processes or Dask; a run directory
per run, resumable: finished runs are kept, the rest redone; its ``results.csv``). The
runs' changes apply to ``<out>/ensemble_base.toml``, the ensemble's base scenario as run
(program inline, passive controller), written once; ``evaluate.csv`` has one row per
(controller, case) with the drawn values and the metrics the statistics use.

A controller is a kind of washsim3d.control.registry.KINDS (its defaults) or a TOML file
with a ``[controller]`` table as in a scenario (a whole scenario file is accepted: only its
``[controller]`` table and its ``name`` are read). The machine follows the kind, as in
``compare-controllers``: a semi-active kind gets the MR dampers
(``machine.set.suspension.damper_kind = "mr"``, so the dampers' friction spread has no
effect there), an active kind a physics step that divides its control period. A bare
``mr_scheduled`` gets the table designed on the SDOF reduction of the ensemble's nominal
machine, once (a manufacturer's one table for every machine of the spread).

Statistics per controller (:func:`statistics`), over its cases with status "ok": median,
p90 (``numpy.percentile``, linear interpolation) and maximum of the walk, p90 of the peak tub
amplitude, of the hardest strike's force and of the spin's 1x vertical force, the total
number of strikes, the mean damper energy and actuator power (None where the summaries do
not hold them), and the stopped cases (diverged or interrupted) with their causes.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from washsim3d.control.registry import KINDS
from washsim3d.errors import InputError
from washsim3d.files import read_toml, write_text
from washsim3d.inputs.ensemble import Ensemble
from washsim3d.inputs.scenario_rules import SEMI_ACTIVE_DAMPERS
from washsim3d.studies.sweep import Sweep, SweepRun, finished_summary, run_prepared

BASE_FILE = "ensemble_base.toml"
CASES_FILE = "evaluate.csv"

METRICS = (
    "walk_m",
    "max_tub_amplitude_m",
    "strike_count",
    "max_strike_force_n",
    "f_ver_spin_n",
    "damper_energy_j",
    "actuator_power_w",
)
"""The summary keys a case row holds (washsim3d.analysis.sections; the last two where present),
beside ``spin_rpm``: the speed the run spun at (a spin supervisor's choice, 0 where it refused
the spin; else the program's spin plateau)."""

SUPERVISOR_ROW_KEYS = ("program_top_rpm", "redistributions", "time_added_s")
"""What a case row takes from a spin supervisor's decision (summary.json ``supervisor``; empty
without one): the program's top speed (what its spin is judged against), the redistributions
it made and the time they added to the cycle."""

WALK_TARGET_M = 0.005
"""m: the walk a spin supervisor must stay under (issue 16: < 5 mm in >= 95 % of cases)."""

KEYS = (
    "controller",
    "cases",
    "walk_median_m",
    "walk_p90_m",
    "walk_p90_ci_m",
    "walk_max_m",
    "peak_amplitude_p90_m",
    "strikes",
    "strike_force_p90_n",
    "spin_f_ver_p90_n",
    "damper_energy_j",
    "actuator_power_w",
    "spin_rpm_mean",
    "walk_below_target_fraction",
    "spin_top_fraction",
    "spins_refused",
    "redistributions_mean",
    "time_added_mean_s",
    "unbalance_spin_median_kg_m",
    "unbalance_spin_p90_kg_m",
    "common_cases",
    "walk_p90_common_m",
    "peak_amplitude_p90_common_m",
    "stopped",
)
"""The keys of a controller's statistics (``washsim3d evaluate --json``). The ``*_common``
ones are over the ``common_cases``: the cases every controller of the evaluation finished,
so that a case one controller stopped in (and which the others may walk most in) does not
leave one p90 and stay in another."""


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of an evaluation: its label (a kind's name or the file's name), kind,
    the scenario changes that set it (``controller.*`` and the machine it needs) and where
    it came from."""

    label: str
    kind: str
    changes: dict[str, Any]
    source: str

    @property
    def digest(self) -> str:
        return hashlib.sha1(json.dumps(self.changes, sort_keys=True).encode()).hexdigest()[:6]

    def run_id(self, case_id: str) -> str:
        return f"{self.label}-{self.digest}__{case_id}"


MAX_CTRL_DT_S = 0.1
"""s: the longest control period (as the scenario's ``controller.ctrl_dt_s``)."""


def check_period(value: Any, *, field: str = "controller.ctrl_dt_s", where: str = "") -> float | None:
    """A control period before any arithmetic on it: None, or a finite number of seconds in
    (0, :data:`MAX_CTRL_DT_S`] (NaN, inf, a string or a list crashed ``round(period / step)``)."""
    if value is None:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or not 0.0 < value <= MAX_CTRL_DT_S
    ):
        allowed = f"a control period > 0 s, at most {MAX_CTRL_DT_S:g} s (a number)"
        raise InputError(field, value, allowed, where=where)
    return float(value)


def machine_changes(kind: str, ensemble: Ensemble, ctrl_dt: float | None = None) -> dict[str, Any]:
    """The scenario changes the machine needs for ``kind``: MR dampers for a semi-active law,
    a physics step dividing an active law's control period (``ctrl_dt``: its own, if set)."""
    info, base = KINDS[kind], ensemble.base
    changes: dict[str, Any] = {}
    damper = base.params.suspension.damper_kind
    if info.needs_mr and damper not in SEMI_ACTIVE_DAMPERS:
        changes["machine.set.suspension.damper_kind"] = "mr"
    if info.active:
        if damper == "mr":
            changes["machine.set.suspension.damper_kind"] = "friction"
        period = ctrl_dt if ctrl_dt is not None else info.default_ctrl_dt
        step = base.data.physics.timestep_s
        ratio = period / step if period is not None else 1.0
        if abs(ratio - round(ratio)) > 1e-6 * ratio or ratio < 1 - 1e-9:
            changes["physics.timestep_s"] = period
    return changes


def entry(
    kind: str,
    ensemble: Ensemble,
    *,
    gains: dict[str, Any] | None = None,
    ctrl_dt: float | None = None,
    label: str | None = None,
    source: str = "",
) -> ControllerEntry:
    """A controller entry of ``kind`` with ``gains`` (None: the kind's defaults; a bare
    ``mr_scheduled``: the table designed on the nominal machine)."""
    gains = dict(gains or {})
    ctrl_dt = check_period(ctrl_dt, where=source)
    changes: dict[str, Any] = {"controller.kind": kind, **machine_changes(kind, ensemble, ctrl_dt)}
    if kind == "mr_scheduled" and not gains:
        from washsim3d.control.design import design_schedule
        from washsim3d.quantities import override

        params = override(ensemble.base.params, {"suspension.damper_kind": "mr"})
        speeds, volts = design_schedule(params)
        gains = {"speeds_rpm": [float(v) for v in speeds], "volts": [float(v) for v in volts]}
    changes.update({f"controller.{k}": v for k, v in gains.items()})
    if ctrl_dt is not None:
        changes["controller.ctrl_dt_s"] = ctrl_dt
    return ControllerEntry(label=label or kind, kind=kind, changes=changes, source=source or kind)


def _label(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.]", "_", text) or "controller"


def controller_entries(
    text: str, ensemble: Ensemble, *, field: str = "--controllers"
) -> list[ControllerEntry]:
    """``--controllers``: comma-separated kinds and controller TOML files, each checked on the
    ensemble's first case."""
    items = [item.strip() for item in text.split(",")]
    if not items or any(not item for item in items):
        raise InputError(
            field, text, "comma-separated controller kinds or TOML files, e.g. passive,mr_scheduled"
        )
    entries: list[ControllerEntry] = []
    for item in items:
        if item in KINDS:
            found = entry(item, ensemble)
        elif item.endswith(".toml") or Path(item).is_file():
            found = _file_entry(item, ensemble, field=field)
        else:
            raise InputError(
                field,
                item,
                "a controller kind (" + ", ".join(KINDS) + ") or a TOML file with a [controller] table",
            )
        if any(e.label == found.label for e in entries):
            raise InputError(field, item, f"controllers with distinct names ({found.label!r} twice)")
        try:
            ensemble.scenario(ensemble.cases[0], found.changes)
        except InputError as err:
            raise InputError(
                err.field, err.value, err.allowed, where=f"{found.source} (on {err.where})"
            ) from None
        entries.append(found)
    return entries


def with_reference(
    text: str, reference: str, ensemble: Ensemble, *, field: str = "--reference"
) -> tuple[list[ControllerEntry], str]:
    """The entries of ``text`` (:func:`controller_entries`) with the paired comparison's
    ``reference`` (a kind or controller file) among them, put first where it is not, and the
    reference's label."""
    entries = controller_entries(text, ensemble)
    for e in entries:
        if reference in (e.label, e.kind, e.source):
            return entries, e.label
    first = controller_entries(reference, ensemble, field=field)[0]
    if any(e.label == first.label for e in entries):
        raise InputError(field, reference, f"a controller whose name {first.label!r} is not taken")
    return [first, *entries], first.label


def _file_entry(item: str, ensemble: Ensemble, *, field: str) -> ControllerEntry:
    raw = read_toml(item, what=field)
    table = raw.get("controller")
    if not isinstance(table, dict):
        raise InputError("controller", table, "a [controller] table (as in a scenario file)", where=item)
    kind = table.get("kind", "passive")
    if kind not in KINDS:
        raise InputError("controller.kind", kind, "one of " + ", ".join(KINDS), where=item)
    gains = {k: v for k, v in table.items() if k not in ("kind", "ctrl_dt_s")}
    name = raw.get("name")
    label = _label(name if isinstance(name, str) else Path(item).stem)
    if label in KINDS and label != kind:  # a row labelled "passive" that is not passive
        allowed = f"a name that is not another controller kind's (this file's kind is {kind})"
        raise InputError("name", name, allowed, where=item)
    ctrl_dt = table.get("ctrl_dt_s")
    return entry(kind, ensemble, gains=gains, ctrl_dt=ctrl_dt, label=label, source=item)


# --- running ----------------------------------------------------------------------------------


def prepared_sweep(ensemble: Ensemble, entries: list[ControllerEntry]) -> Sweep:
    """The runs of ``entries`` x the ensemble's cases, as a sweep of the executor."""
    runs = [
        SweepRun(run_id=e.run_id(case.case_id), changes={**case.changes, **e.changes})
        for e in entries
        for case in ensemble.cases
    ]
    keys = ("controller.kind", "load.unbalance_kg", "load.unbalance_position", "floor.mu")
    return Sweep(name=ensemble.name, base=ensemble.base, runs=tuple(runs), grid_keys=keys)


def write_base(ensemble: Ensemble, out: Path) -> Path:
    """``<out>/ensemble_base.toml``: the ensemble's base scenario as run, a passive controller
    (each run sets its own). A directory holding another base is refused."""
    data = ensemble.base.as_run()
    data["controller"] = {"kind": "passive"}
    text = tomli_w.dumps(data)
    path = out / BASE_FILE
    if path.exists() and path.read_text() != text:
        raise InputError(
            "--out", str(out), f"a new directory or one of this ensemble (it holds another {BASE_FILE})"
        )
    out.mkdir(parents=True, exist_ok=True)
    if not path.exists():
        write_text(path, text)
    return path


def run_entries(
    ensemble: Ensemble,
    entries: list[ControllerEntry],
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    on_done: Callable[[str, dict[str, Any]], None] | None = None,
    say: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every entry on every case (the finished runs in ``out`` kept); the case rows
    (:func:`case_rows`), also written to ``<out>/evaluate.csv`` (``say``: a progress line now
    and then while a large evaluation's runs are checked)."""
    from washsim3d.inputs.ensemble import progress_note

    tick = progress_note("checking the runs", len(entries) * len(ensemble.cases), say)
    for i, e in enumerate(entries):  # every run checked before any starts, as a sweep's grid points
        for case in ensemble.cases:
            tick(i * len(ensemble.cases) + case.index)
            try:
                ensemble.scenario(case, e.changes)
            except InputError as err:
                where = f"{e.source} on case {case.index} of {ensemble.path} ({err.where})"
                raise InputError(err.field, err.value, err.allowed, where=where) from None
    base = write_base(ensemble, out)
    run_prepared(
        prepared_sweep(ensemble, entries), base, out, workers=workers, scheduler=scheduler, on_done=on_done
    )
    rows = case_rows(ensemble, entries, out)
    write_cases(rows, out / CASES_FILE)
    return rows


def case_rows(ensemble: Ensemble, entries: list[ControllerEntry], out: Path) -> list[dict[str, Any]]:
    """One row per (controller, case): labels, the values drawn, status, cause and :data:`METRICS`."""
    rows = []
    for e in entries:
        for case in ensemble.cases:
            run_id = e.run_id(case.case_id)
            summary = finished_summary(out / run_id) or {"status": "missing"}
            status = summary.get("status", "ok")
            row: dict[str, Any] = {
                "controller": e.label,
                "kind": e.kind,
                "case": case.index,
                "run_id": run_id,
                **case.drawn,
                "status": status,
                "time_s": summary.get("time_s"),
                "cause": summary.get("cause") or summary.get("stage"),
            }
            if status == "ok":
                check_metrics(summary, out / run_id / "summary.json")
            row.update({k: summary.get(k) if status == "ok" else None for k in METRICS})
            row["spin_rpm"] = _spin_rpm(summary) if status == "ok" else None
            # the unbalance the case spun with: a point load's m_u, a laundry load's as its
            # distribution left it (measured in the spin)
            measured = (summary.get("unbalance") or {}) if status == "ok" else {}
            row["unbalance_spin_kg_m"] = measured.get("unbalance_spin_kg_m")
            # a spin supervisor's program: its top speed, and what redistributing cost
            supervised = (summary.get("supervisor") or {}) if status == "ok" else {}
            for key in SUPERVISOR_ROW_KEYS:
                row[key] = supervised.get(key)
            rows.append(row)
    return rows


REQUIRED_METRICS = ("walk_m", "max_tub_amplitude_m", "strike_count")
"""The metrics every "ok" summary holds (washsim3d.studies.metrics)."""


def check_metrics(summary: dict[str, Any], path: Path) -> None:
    """An "ok" summary counted in the statistics holds its metrics, each a finite number (or
    None where the metric may be absent): a summary edited or written by something else is
    refused naming its file, not counted as a case over fewer values, nor printed as nan."""
    for key in (*METRICS, "spin_rpm"):
        value = summary.get(key)
        if value is None and key not in REQUIRED_METRICS:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(
                key,
                value,
                f'a finite number in an "ok" summary ({path}: not written by a finished run; '
                "delete its run directory and the same command redoes it)",
            )


def _spin_rpm(summary: dict[str, Any]) -> float | None:
    """The speed a run spun at (rpm): its supervisor's choice (0: refused), else its spin plateau."""
    decision = summary.get("supervisor")
    if decision:
        return float(decision["spin_rpm"])
    return summary.get("spin_rpm")


def write_cases(rows: list[dict[str, Any]], path: Path) -> Path:
    buffer = io.StringIO()
    if rows:
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
    write_text(path, buffer.getvalue())
    return path


# --- statistics -------------------------------------------------------------------------------


def _supervision(ok: list[dict[str, Any]]) -> dict[str, Any]:
    """A spin supervisor's statistics over its finished cases (None without one): its mean
    spin as a fraction of the program's top speed (issue 24: >= 90 %), the spins it refused,
    the redistributions and the cycle time they added per case, and the unbalance the cases
    spun with (a laundry load's, as its distribution left it)."""
    top, spin = _values(ok, "program_top_rpm"), _values(ok, "spin_rpm")
    supervised = bool(top) and len(top) == len(spin)
    redistributions, added = _values(ok, "redistributions"), _values(ok, "time_added_s")
    unbalance = _values(ok, "unbalance_spin_kg_m")
    return {
        "spin_top_fraction": float(np.mean(spin) / np.mean(top)) if supervised and np.mean(top) > 0 else None,
        "spins_refused": sum(1 for v in spin if v == 0.0) if supervised else None,
        "redistributions_mean": float(np.mean(redistributions)) if redistributions else None,
        "time_added_mean_s": float(np.mean(added)) if added else None,
        "unbalance_spin_median_kg_m": _p(unbalance, 50),
        "unbalance_spin_p90_kg_m": _p(unbalance, 90),
    }


def _values(rows: list[dict[str, Any]], key: str) -> list[float]:
    return [float(r[key]) for r in rows if r.get(key) not in (None, "")]


def _p(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


P90_CONFIDENCE = 0.9
"""The confidence level of ``walk_p90_ci_m``."""
BOOTSTRAP_RESAMPLES = 4000
BOOTSTRAP_SEED = 16
"""The bootstrap's resamples and seed: fixed, so the same cases give the same interval."""


def p90_interval(values: list[float]) -> list[float] | None:
    """[low, high]: the percentile bootstrap's 90 % confidence interval of the p90 of ``values``
    (scipy.stats.bootstrap; the cases are the sample). A p90 over 32 cases, whose walks span
    orders of magnitude, moves by tens of percent between samples; this says how far. None
    below 2 values."""
    if len(values) < 2:
        return None
    if min(values) == max(values):  # every resample is the same: no spread to estimate
        return [float(values[0]), float(values[0])]
    from scipy.stats import bootstrap

    result = bootstrap(
        (np.asarray(values, float),),
        lambda x, axis: np.percentile(x, 90, axis=axis),
        confidence_level=P90_CONFIDENCE,
        n_resamples=BOOTSTRAP_RESAMPLES,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(BOOTSTRAP_SEED),
    )
    return [float(result.confidence_interval.low), float(result.confidence_interval.high)]


def statistics(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per controller (in the rows' order) the :data:`KEYS`, over its "ok" cases (module docstring)."""
    out = []
    labels = list(dict.fromkeys(r["controller"] for r in rows))
    finished = [
        {r["case"] for r in rows if r["controller"] == label and r["status"] == "ok"} for label in labels
    ]
    common = set.intersection(*finished) if finished else set()
    for label in labels:
        mine = [r for r in rows if r["controller"] == label]
        ok = [r for r in mine if r["status"] == "ok"]
        shared = [r for r in ok if r["case"] in common]
        walk = _values(ok, "walk_m")
        energy, power = _values(ok, "damper_energy_j"), _values(ok, "actuator_power_w")
        stats: dict[str, Any] = {
            "controller": label,
            "cases": len(ok),
            "walk_median_m": _p(walk, 50),
            "walk_p90_m": _p(walk, 90),
            "walk_p90_ci_m": p90_interval(walk),
            "walk_max_m": max(walk) if walk else None,
            "peak_amplitude_p90_m": _p(_values(ok, "max_tub_amplitude_m"), 90),
            "strikes": int(sum(_values(ok, "strike_count"))),
            "strike_force_p90_n": _p(_values(ok, "max_strike_force_n"), 90),
            "spin_f_ver_p90_n": _p(_values(ok, "f_ver_spin_n"), 90),
            "damper_energy_j": float(np.mean(energy)) if energy else None,
            "actuator_power_w": float(np.mean(power)) if power else None,
            "spin_rpm_mean": float(np.mean(spin)) if (spin := _values(ok, "spin_rpm")) else None,
            "walk_below_target_fraction": float(np.mean(np.array(walk) < WALK_TARGET_M)) if walk else None,
            **_supervision(ok),
            "common_cases": len(shared),
            "walk_p90_common_m": _p(_values(shared, "walk_m"), 90),
            "peak_amplitude_p90_common_m": _p(_values(shared, "max_tub_amplitude_m"), 90),
            "stopped": [
                {"case": r["case"], "status": r["status"], "time_s": r.get("time_s"), "cause": r.get("cause")}
                for r in mine
                if r["status"] != "ok"
            ],
        }
        out.append(stats)
    return out


def table(stats: list[dict[str, Any]], *, ensemble: Ensemble, out: Path) -> list[str]:
    """The lines ``washsim3d evaluate`` prints (mm, N)."""

    def mm(v: float | None) -> str:
        return "     -" if v is None else f"{v * 1e3:6.2f}"

    def n(v: float | None) -> str:
        return "     -" if v is None else f"{v:6.0f}"

    def fraction(v: float | None) -> str:
        return "    -" if v is None else f"{v:5.0%}"

    w = max([24, *(len(s["controller"]) for s in stats)])  # the label column fits the longest
    lines = [
        f"{ensemble.name} (seed {ensemble.seed}, {len(ensemble.cases)} cases), runs in {out}",
        f"{'controller':<{w}} cases walk med/p90/max [mm]    amp p90 [mm] strikes F_strike p90 [N] "
        "F_ver spin p90 [N] spin mean [rpm] <5 mm stopped",
    ]
    common = stats[0]["common_cases"] if stats else 0
    for s in stats:
        stopped = s["stopped"]
        first = f" ({stopped[0]['status']}: {stopped[0]['cause']})" if stopped else ""
        lines.append(
            f"{s['controller']:<{w}} {s['cases']:5d} {mm(s['walk_median_m'])} {mm(s['walk_p90_m'])} "
            f"{mm(s['walk_max_m'])}      {mm(s['peak_amplitude_p90_m'])} {s['strikes']:7d}"
            f"           {n(s['strike_force_p90_n'])}             {n(s['spin_f_ver_p90_n'])} "
            f"         {n(s['spin_rpm_mean'])} {fraction(s['walk_below_target_fraction'])} "
            f"{len(stopped)}{first}"
        )
    lines.append(f"p90 walk with its {P90_CONFIDENCE:.0%} bootstrap interval over the cases [mm]:")
    for s in stats:
        ci = s["walk_p90_ci_m"]
        interval = f"[{mm(ci[0]).strip()}, {mm(ci[1]).strip()}]" if ci else "-"
        lines.append(f"  {s['controller']:<{w}} {mm(s['walk_p90_m'])} {interval}")
    if stats and any(s["common_cases"] != s["cases"] for s in stats):
        lines.append(f"on the {common} cases every controller finished (walk p90, amplitude p90 [mm]):")
        lines += [
            f"  {s['controller']:<{w}} {mm(s['walk_p90_common_m'])} {mm(s['peak_amplitude_p90_common_m'])}"
            for s in stats
        ]
    return lines
