"""``washsim3d report DIR``: a run's, a sweep's or an evaluation's results as a Markdown page
with its figures, made only from what the directory holds (summary.json, results.csv,
evaluate.csv, the scenario as run, the provenance each run recorded).

The docs' results pages are this module's output (``docs/results/regenerate.sh``), so a
number on them is never typed by hand: each page names the directory, the commit and the
library versions that produced it, and the command that remakes it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from washsim3d.errors import InputError
from washsim3d.files import read_toml, write_text
from washsim3d.studies.provenance import provenance

PAGE = "index.md"
"""The report's page in its output folder (what mkdocs serves as the folder's page)."""

ALLOWED = (
    "a run directory (summary.json), a sweep directory (results.csv and sweep_setup.json)"
    " or an evaluation directory (evaluate.csv)"
)


@dataclass(frozen=True)
class Metric:
    """A summary.json key as a report row: label, unit, the factor from SI, decimals."""

    key: str
    label: str
    unit: str
    scale: float = 1.0
    digits: int = 3


RUN_METRICS = (
    Metric("walk_m", "net walk (start to end)", "mm", 1e3),
    Metric("baseline_walk_m", "net walk of the baseline (no unbalance)", "mm", 1e3),
    Metric("walk_path_m", "walk path (length of the cabinet's track)", "mm", 1e3),
    Metric("walk_yaw_rad", "walk yaw", "mrad", 1e3),
    Metric("max_tub_amplitude_m", "max tub amplitude", "mm", 1e3),
    Metric("min_clearance_m", "min clearance to a wall", "mm", 1e3, 1),
    Metric("strike_count", "strikes (tub on a wall)", "", 1.0, 0),
    Metric("max_strike_force_n", "hardest strike", "N", 1.0, 1),
    Metric("max_f_ver_n", "max F_ver (vertical force on the floor, 1x)", "N", 1.0, 1),
    Metric("max_f_hor_n", "max F_hor (horizontal force on the floor)", "N", 1.0, 1),
    Metric("f_hor_over_f_ver_spin", "F_hor / F_ver at the spin (thesis: 0.25)", "", 1.0, 2),
    Metric("first_slide_rpm", "first slide, drum speed", "rpm", 1.0, 0),
    Metric("first_slide_program_rpm", "first slide, program speed", "rpm", 1.0, 0),
    Metric("sdof_first_slide_rpm", "SDOF twin's first slide (eq. 2.14)", "rpm", 1.0, 0),
    Metric("sdof_dynamic_first_slide_rpm", "SDOF twin's first slide (dynamic criterion)", "rpm", 1.0, 0),
    Metric("hop_s", "time hopping (all feet off)", "s", 1.0, 2),
    Metric("rocking_s", "time rocking (some feet off, not all)", "s", 1.0, 2),
    Metric("chatter_s", "time chattering (floor normal force off the weight by > 5 %)", "s", 1.0, 2),
    Metric("damper_energy_j", "energy dissipated in the dampers", "J", 1.0, 1),
    Metric("actuator_power_w", "mean actuator power", "W", 1.0, 2),
)
"""The run report's headline rows, in the order an engineer reads them."""

SWEEP_COLUMNS = (
    Metric("walk_m", "walk", "mm", 1e3),
    Metric("max_tub_amplitude_m", "max amplitude", "mm", 1e3, 2),
    Metric("min_clearance_m", "min clearance", "mm", 1e3, 1),
    Metric("max_f_ver_n", "max F_ver", "N", 1.0, 0),
    Metric("first_slide_rpm", "first slide", "rpm", 1.0, 0),
    Metric("sdof_dynamic_first_slide_rpm", "SDOF slide (dyn.)", "rpm", 1.0, 0),
    Metric("chatter_s", "chatter", "s", 1.0, 2),
)
"""The columns of a sweep's results table beside its grid values (results.csv keys)."""


def number(value: Any, metric: Metric) -> str:
    """A value as the report prints it ("none": the event never happened, "-": not recorded)."""
    if value is None or value == "":
        return "none" if metric.key.endswith("_rpm") or metric.key.endswith("_s") else "-"
    value = float(value) * metric.scale
    if not math.isfinite(value):
        return "-"
    return f"{value:.{metric.digits}f}"


def _table(header: list[str], rows: list[list[str]], right: set[int] | None = None) -> list[str]:
    align = [" ---: |" if i in (right or set()) else " --- |" for i in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "|" + "".join(align)]
    return lines + ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]


def _code(text: str, language: str = "") -> list[str]:
    return [f"```{language}", text.rstrip("\n"), "```"]


def _finished(summaries: list[Path]) -> str:
    """When the runs ended (their summary.json files' times, UTC, to the minute)."""
    times = sorted(datetime.fromtimestamp(p.stat().st_mtime, tz=UTC) for p in summaries if p.is_file())
    if not times:
        return "no finished run"
    first, last = (t.strftime("%Y-%m-%d %H:%M UTC") for t in (times[0], times[-1]))
    return f"run {first}" if first == last else f"runs from {first} to {last}"


def _provenance(
    recorded: dict[str, Any] | None, *, where: Path, out: Path, summaries: list[Path]
) -> list[str]:
    """Who made the numbers (the run's recorded provenance, when) and who made the page."""
    made = provenance()
    keys = ("git_commit", "washsim3d", "python", "mujoco", "numpy", "numba", "cpu")
    rows = [[k, f"`{(recorded or {}).get(k)}`", f"`{made.get(k)}`"] for k in keys]
    return [
        "## Provenance",
        "",
        f"Numbers from the directory `{where}` ({_finished(summaries)}), as its runs recorded them"
        " (summary.json `provenance`); the page made by the report command below.",
        "",
        *_table(["", "the run", "this report"], rows),
        "",
        "Remake this page:",
        "",
        *_code(f"washsim3d report {where} --out {out}", "bash"),
        "",
    ]


def _figures(made: list[Path], out: Path, notes: list[str]) -> list[str]:
    lines = ["## Figures", ""]
    for path in made:
        lines += [f"![{path.stem}]({path.relative_to(out).as_posix()})", ""]
    return lines + [f"- {n}" for n in notes] + ([""] if notes else [])


def _try_figures(make: Callable[[], list[Path]]) -> tuple[list[Path], list[str]]:
    """The figures, or a note why there are none (matplotlib is the ``figures`` extra)."""
    from washsim3d.viz.figures import have_matplotlib

    if not have_matplotlib():
        return [], ["no figures: matplotlib is not installed (pip install -e '.[figures]')"]
    return [p for p in make() if p is not None], []


# --- a run ------------------------------------------------------------------------------------


def run_report(run_dir: Path, out: Path) -> list[str]:
    """The page of one run directory (its figures written into ``out``)."""
    from washsim3d.inputs.scenario import load_scenario
    from washsim3d.studies import experiment
    from washsim3d.viz.figures import run_figures

    summary = json.loads((run_dir / "summary.json").read_text())
    scenario_file = run_dir / "scenario.toml"
    scenario = load_scenario(scenario_file)
    lines = [f"# Run `{scenario.name}`", ""]
    if scenario.data.description:
        lines += [scenario.data.description, ""]
    if scenario.data.reproduces:
        lines += [f"Reproduces: {scenario.data.reproduces}.", ""]
    lines += [
        f"Status **{summary.get('status', '?')}**, {scenario.duration_s:g} s of program, "
        f"controller `{(summary.get('controller') or {}).get('kind', 'passive')}`.",
        "",
        "## Results",
        "",
        *_table(
            ["quantity", "value", "unit"],
            [[m.label, number(summary.get(m.key), m), m.unit] for m in RUN_METRICS if m.key in summary],
            right={1},
        ),
        "",
    ]
    segments = summary.get("walk_by_segment") or []
    if segments:
        seg = Metric("walk_m", "", "mm", 1e3)
        lines += [
            "## Walk by segment",
            "",
            *_table(
                ["segment", "kind", "from [s]", "to [s]", "drum speed [rpm]", "net walk [mm]", "path [mm]"],
                [
                    [
                        s["segment"],
                        s["kind"],
                        f"{s['start_s']:g}",
                        f"{s['end_s']:g}",
                        f"{s['speed_rpm_min']:.0f}–{s['speed_rpm_max']:.0f}",
                        number(s["walk_m"], seg),
                        number(s["path_m"], seg),
                    ]
                    for s in segments
                ],
                right={0, 2, 3, 5, 6},
            ),
            "",
        ]
    printed = "\n".join(experiment.table(summary, scenario=scenario, out=run_dir))
    lines += ["## As `washsim3d run` prints it", "", *_code(printed, "text"), ""]
    made, notes = _try_figures(lambda: run_figures(run_dir, out))
    lines += _figures(made, out, notes)
    lines += ["## Scenario as run", "", *_code(scenario_file.read_text(), "toml"), ""]
    return lines + _provenance(
        summary.get("provenance"), where=run_dir, out=out, summaries=[run_dir / "summary.json"]
    )


# --- a sweep ----------------------------------------------------------------------------------


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _first_provenance(directory: Path, run_ids: list[str]) -> dict[str, Any] | None:
    """The provenance of the first run that recorded one (a sweep's runs share a process's)."""
    for run_id in run_ids:
        path = directory / run_id / "summary.json"
        if path.exists():
            recorded = json.loads(path.read_text()).get("provenance")
            if recorded:
                return recorded
    return None


def sweep_report(sweep_dir: Path, out: Path) -> list[str]:
    """The page of a sweep directory: its grid, the results table, the figure its grid has."""
    setup = json.loads((sweep_dir / "sweep_setup.json").read_text())
    rows = _csv_rows(sweep_dir / "results.csv")
    header = list(rows[0]) if rows else []
    grid = [k for k in header if "." in k]
    base = setup.get("base", {})
    name = setup.get("name") or sweep_dir.name
    lines = [f"# Sweep `{name}`", ""]
    if base.get("description"):
        lines += [f"Base scenario `{base.get('name')}`: {base['description']}.", ""]
    done = sum(r["status"] == "ok" for r in rows)
    lines += [
        f"{len(rows)} runs over {', '.join(f'`{k}`' for k in grid)}; {done} finished (status ok).",
        "",
        "## Results",
        "",
    ]
    columns = [m for m in SWEEP_COLUMNS if m.key in header]
    table_rows = [[*(r[k] for k in grid), r["status"], *(number(r[m.key], m) for m in columns)] for r in rows]
    lines += _table(
        [*grid, "status", *(f"{m.label} [{m.unit}]" for m in columns)],
        table_rows,
        right=set(range(len(grid) + 1, len(grid) + 1 + len(columns))),
    )
    lines.append("")
    sweep_file = sweep_dir / "sweep_base.toml"
    figures: list[Callable[[], Path]] = []
    if "load.unbalance_kg" in grid and {"load.unbalance_position", "program.spin_rpm"} & set(grid):
        from washsim3d.inputs.scenario import load_scenario
        from washsim3d.viz import walk_unbalance
        from washsim3d.viz.figures import walk_map_figure

        base_scenario = load_scenario(sweep_file)
        if "program.spin_rpm" in grid:  # the walk map: unbalance x spin speed
            results = sweep_dir / "results.csv"
            figures.append(lambda: walk_map_figure(results, out / "walk_map.png", base=base_scenario))
        else:  # walk against unbalance, per axial position
            table = walk_unbalance.table(walk_unbalance.sweep_rows(sweep_dir))
            lines += ["## Walk against unbalance", "", *table, ""]
            png = out / "walk_against_unbalance.png"
            figures.append(
                lambda: walk_unbalance.walk_against_unbalance_figure(sweep_dir, png, base=base_scenario)
            )
    if "load.lump_seed" in grid:  # laundry loads over their seeds: what the distribution left
        from washsim3d.viz import unbalance_distribution as dist

        seeds = dist.sweep_rows(sweep_dir)
        if seeds:
            lines += [
                "## The unbalance the distribution left",
                "",
                "Measured from the lumps when the spin supervisor estimated it, and its estimate from"
                " the speed ripple (`washsim3d.viz.unbalance_distribution`):",
                "",
                *dist.table(seeds),
                "",
            ]
            png = out / "unbalance_distribution.png"
            figures.append(lambda: dist.figure(seeds, png, title=f"{name}: {len(seeds)} runs"))
    made, notes = _try_figures(lambda: [f() for f in figures])
    if made or notes:
        lines += _figures(made, out, notes)
    if sweep_file.exists():
        lines += ["## Base scenario as run", "", *_code(sweep_file.read_text(), "toml"), ""]
    recorded = _first_provenance(sweep_dir, [r["run_id"] for r in rows])
    summaries = [sweep_dir / r["run_id"] / "summary.json" for r in rows]
    return lines + _provenance(recorded, where=sweep_dir, out=out, summaries=summaries)


# --- an evaluation ----------------------------------------------------------------------------


_PAIRED_LABELS = {
    "walk_p90_diff_m": "walk p90 [mm]",
    "walk_median_diff_m": "walk median [mm]",
    "peak_amplitude_p90_diff_m": "amplitude p90 [mm]",
    "strikes_mean_diff": "strikes per case",
    "spin_f_ver_p90_diff_n": "spin F_ver p90 [N]",
}
"""The paired table's columns: washsim3d.analysis.paired.PAIRED_METRICS, with units."""


def _paired_row(result: dict[str, Any]) -> list[str]:
    """A controller's paired differences: each as difference [interval] (verdict)."""
    cells = [str(result["controller"]), str(result["paired_cases"])]
    for key in _PAIRED_LABELS:
        scale, digits = (1e3, 1) if key.endswith("_m") else (1.0, 1)
        value, ci = result.get(key), result.get(key.replace("_diff", "_diff_ci"))
        if value is None or ci is None:
            cells.append("-")
            continue
        cells.append(
            f"{value * scale:+.{digits}f} [{ci[0] * scale:+.{digits}f}, {ci[1] * scale:+.{digits}f}]"
            f" ({result['verdict'][key]})"
        )
    fraction, sign, wil = result["improved_fraction"], result["sign_test_p"], result["wilcoxon_p"]
    cells += [
        "-" if fraction is None else f"{fraction:.0%}",
        "-" if sign is None else f"{sign:.3g}",
        "-" if wil is None else f"{wil:.3g}",
    ]
    return cells


def _supervision_table(stats: list[dict[str, Any]]) -> list[str]:
    """The spin supervisors' table of an evaluation page (none without one): the spin they
    allowed against the program's top speed beside the walk target, what redistributing cost,
    and the unbalance the cases spun with."""
    from washsim3d.studies import evaluate

    supervised = [s for s in stats if s.get("spin_top_fraction") is not None]
    if not supervised:
        return []
    kg = Metric("", "", "kg m", 1.0, 3)
    sec = Metric("", "", "s", 1.0, 1)

    def share(v: Any) -> str:
        return "-" if v is None else f"{v:.0%}"

    target = f"{evaluate.WALK_TARGET_M * 1e3:g}"
    return [
        "## Spin supervision",
        "",
        f"Each supervisor's spin over its finished cases: its mean as a share of the program's top speed,"
        f" the spins it refused, the cases that walked under {target} mm (issue 24's bar: at least 95 % of"
        " them at a mean spin of at least 90 % of the top speed), the redistributions and the cycle time"
        " they added per case, and the unbalance the cases spun with (a laundry load's as its"
        " distribution left it, measured in the spin).",
        "",
        *_table(
            [
                "controller",
                "cases",
                "spin mean [rpm]",
                "of the top speed",
                "refused",
                f"walk < {target} mm",
                "redistributions per case",
                "time added per case [s]",
                "m_u in the spin median / p90 [kg m]",
            ],
            [
                [
                    s["controller"],
                    s["cases"],
                    f"{s['spin_rpm_mean']:.0f}",
                    share(s["spin_top_fraction"]),
                    s["spins_refused"],
                    share(s["walk_below_target_fraction"]),
                    "-" if s["redistributions_mean"] is None else f"{s['redistributions_mean']:.2f}",
                    number(s["time_added_mean_s"], sec),
                    f"{number(s['unbalance_spin_median_kg_m'], kg)}"
                    f" / {number(s['unbalance_spin_p90_kg_m'], kg)}",
                ]
                for s in supervised
            ],
            right=set(range(1, 9)),
        ),
        "",
    ]


def evaluation_report(eval_dir: Path, out: Path) -> list[str]:
    """The page of an evaluation directory: each controller's statistics over the cases."""
    from washsim3d.studies import evaluate
    from washsim3d.viz.ensemble_figures import walk_amplitude_figure

    rows: list[dict[str, Any]] = [
        {k: (None if v == "" else v) for k, v in r.items()} for r in _csv_rows(eval_dir / evaluate.CASES_FILE)
    ]
    for r in rows:  # the case index as evaluate has it: the pairs in its order (10 after 9, not 1)
        r["case"] = int(r["case"])
    stats = evaluate.statistics(rows)
    base_file = eval_dir / evaluate.BASE_FILE
    base = read_toml(base_file, what="scenario") if base_file.exists() else {}
    lines = [f"# Evaluation `{eval_dir.name}`", ""]
    if base.get("description"):
        lines += [f"Ensemble base scenario `{base.get('name')}`: {base['description']}.", ""]
    mm = Metric("", "", "mm", 1e3, 2)
    n = Metric("", "", "N", 1.0, 0)
    lines += [
        "## Statistics per controller",
        "",
        "Over each controller's finished cases (`washsim3d.studies.evaluate.statistics`).",
        "",
        *_table(
            [
                "controller",
                "cases",
                "walk median [mm]",
                "walk p90 [mm]",
                "walk max [mm]",
                "amplitude p90 [mm]",
                "strikes",
                "F_strike p90 [N]",
                "stopped",
            ],
            [
                [
                    s["controller"],
                    s["cases"],
                    number(s["walk_median_m"], mm),
                    number(s["walk_p90_m"], mm),
                    number(s["walk_max_m"], mm),
                    number(s["peak_amplitude_p90_m"], mm),
                    s["strikes"],
                    number(s["strike_force_p90_n"], n),
                    len(s["stopped"]),
                ]
                for s in stats
            ],
            right=set(range(1, 9)),
        ),
        "",
        *_supervision_table(stats),
    ]
    labels = list(dict.fromkeys(str(r["controller"]) for r in rows))
    if len(labels) > 1:
        from washsim3d.analysis import paired

        # the directory does not record evaluate's --reference: passive (its default) when it ran
        reference = "passive" if "passive" in labels else labels[0]
        results = paired.paired(rows, reference)
        lines += [
            "## Paired comparison",
            "",
            f"Each controller against `{reference}` on the cases both finished"
            " (`washsim3d.analysis.paired`): the difference controller − reference of each"
            f" statistic, its {paired.PAIRED_CONFIDENCE:.0%} bootstrap interval (the cases resampled"
            " jointly) and its verdict; lower is better.",
            "",
            *_table(
                [
                    "controller",
                    "cases",
                    *(f"{label} (verdict)" for label in _PAIRED_LABELS.values()),
                    "walks less in",
                    "sign test p",
                    "Wilcoxon p",
                ],
                [_paired_row(r) for r in results],
                right=set(range(1, 10)),
            ),
            "",
            "As `washsim3d evaluate` prints it:",
            "",
            *_code("\n".join(paired.table(results)), "text"),
            "",
        ]
    title = f"{eval_dir.name}: {len(rows)} runs"
    png = out / "walk_vs_amplitude.png"
    made, notes = _try_figures(lambda: [walk_amplitude_figure(stats, png, title=title)])
    if made or notes:
        lines += _figures(made, out, notes)
    if base_file.exists():
        lines += ["## Ensemble base scenario as run", "", *_code(base_file.read_text(), "toml"), ""]
    run_ids = [str(r.get("run_id")) for r in rows if r.get("run_id")]
    recorded = _first_provenance(eval_dir, run_ids)
    summaries = [eval_dir / run_id / "summary.json" for run_id in run_ids]
    return lines + _provenance(recorded, where=eval_dir, out=out, summaries=summaries)


# --- the command ------------------------------------------------------------------------------


def kind_of(directory: Path) -> str:
    """What ``directory`` holds: "run", "sweep" or "evaluation" (InputError: none of them)."""
    from washsim3d.studies import evaluate

    if (directory / "summary.json").is_file():
        return "run"
    if (directory / evaluate.CASES_FILE).is_file():
        return "evaluation"
    if (directory / "results.csv").is_file() and (directory / "sweep_setup.json").is_file():
        return "sweep"
    raise InputError("RUN_OR_STUDY_DIR", str(directory), ALLOWED)


REPORTS = {"run": run_report, "sweep": sweep_report, "evaluation": evaluation_report}


def report(directory: str | Path, out: str | Path | None = None) -> dict[str, Any]:
    """Write ``directory``'s report into ``out`` (default ``<directory>/report``): the page
    (:data:`PAGE`) and its figures; returns {"kind", "page", "figures"}."""
    directory = Path(directory)
    kind = kind_of(directory)
    out = Path(out) if out is not None else directory / "report"
    if out.exists() and not out.is_dir():
        raise InputError("--out", str(out), "a folder (this is a file)")
    out.mkdir(parents=True, exist_ok=True)
    lines = REPORTS[kind](directory, out)
    page = out / PAGE
    write_text(page, "\n".join(lines).rstrip("\n") + "\n")
    figures = sorted(str(p) for p in out.glob("*.png"))
    return {"kind": kind, "page": str(page), "figures": figures}
