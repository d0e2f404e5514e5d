"""Pair two evaluations of the same drawn cases, case by case: passive in one directory
against passive in another (another physics step, say), with :func:`washsim3d.analysis.paired.paired`.

    .venv/bin/python docs/results/pair_evaluations.py REFERENCE_DIR OTHER_DIR [CONTROLLER]
    .venv/bin/python docs/results/pair_evaluations.py REFERENCE_DIR OTHER_DIR --effect CONTROLLER [LABEL]

Each directory is a ``washsim3d evaluate`` output (its ``evaluate.csv``). The cases are paired
by index; their drawn values must agree (the same ensemble seed and ranges), else it stops.
Below the paired table it prints how far the walks land apart case by case (:func:`case_spread`):
what tells a step error or a chaotic walk (large differences on single cases) from a small
systematic shift (all of them small).

With ``--effect CONTROLLER`` it asks instead whether the other setup keeps a controller's
effect: CONTROLLER - passive in each directory, paired, and the change between the two with
the four runs of a case resampled jointly (:func:`washsim3d.analysis.paired.effect_change_interval`).
LABEL is the controller's label in the other directory where it differs (a copy of the
controller file with its own control period, say).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from washsim3d.analysis import paired

METRICS = ("walk_m", "max_tub_amplitude_m", "strike_count", "f_ver_spin_n")
DRAWN = ("unbalance_kg_m", "unbalance_axial_m", "floor_mu")


def case_rows(directory: Path, label: str, controller: str) -> list[dict[str, object]]:
    """``controller``'s case rows of an evaluation, relabelled ``label``, metrics as floats."""
    rows = []
    with open(directory / "evaluate.csv") as file:
        for r in csv.DictReader(file):
            if r["controller"] != controller:
                continue
            row: dict[str, object] = {"controller": label, "case": int(r["case"]), "status": r["status"]}
            row["drawn"] = tuple(r[k] for k in DRAWN)
            row.update({k: float(r[k]) if r[k] else None for k in METRICS})
            rows.append(row)
    return rows


VISIBLE_WALK_M = 1e-3
"""A walk an engineer sees (1 mm): below it the cases creep and a relative difference means nothing."""


def case_spread(reference: list[dict[str, object]], other: list[dict[str, object]]) -> list[str]:
    """Lines on |walk difference| case by case: over every paired case, and over those where
    either run walks at least :data:`VISIBLE_WALK_M` (in mm and relative to the reference)."""
    walks = {r["case"]: r["walk_m"] for r in reference if r["status"] == "ok"}
    pairs = [(walks[r["case"]], r["walk_m"]) for r in other if r["status"] == "ok" and r["case"] in walks]
    a, b = (np.array(v, dtype=float) for v in zip(*pairs, strict=True))
    d = np.abs(b - a)
    lines = [f"case by case, |walk difference| over {d.size} cases: max {d.max() * 1e3:.3g} mm"]
    seen = (a >= VISIBLE_WALK_M) | (b >= VISIBLE_WALK_M)
    if seen.any():
        rel = d[seen] / np.maximum(a[seen], VISIBLE_WALK_M)
        apart = int((d[seen] >= VISIBLE_WALK_M).sum())
        lines.append(
            f"  the {int(seen.sum())} cases walking >= {VISIBLE_WALK_M * 1e3:g} mm in either: median"
            f" {np.median(d[seen]) * 1e3:.3g} mm ({100 * np.median(rel):.2g} % of the reference's walk),"
            f" max {d[seen].max() * 1e3:.3g} mm ({100 * rel.max():.2g} %); {apart} differ by"
            f" >= {VISIBLE_WALK_M * 1e3:g} mm"
        )
    return lines


EFFECT_METRICS = {
    "walk p90 [mm]": ("walk_m", 1e3, 90),
    "walk median [mm]": ("walk_m", 1e3, 50),
    "amplitude p90 [mm]": ("max_tub_amplitude_m", 1e3, 90),
    "spin F_ver p90 [N]": ("f_ver_spin_n", 1.0, 90),
}
"""The effects ``--effect`` compares: (metric, scale to the unit shown, percentile)."""


def effect_lines(reference_dir: Path, other_dir: Path, controller: str, other_label: str) -> list[str]:
    """``controller`` - passive in each directory and the change of that effect from the
    first to the second, on the cases all four runs finished (see the module doc)."""
    runs = [
        case_rows(reference_dir, "A passive", "passive"),
        case_rows(reference_dir, "A controller", controller),
        case_rows(other_dir, "B passive", "passive"),
        case_rows(other_dir, "B controller", other_label),
    ]
    ok = [{r["case"]: r for r in rows if r["status"] == "ok"} for rows in runs]
    cases = sorted(set.intersection(*(set(o) for o in ok)))
    if len(cases) < 2:
        sys.exit(f"fewer than 2 cases finished in all four runs of {controller}")
    lines = [
        f"{controller} - passive, in {reference_dir.name} (A) and {other_dir.name} (B), on the"
        f" {len(cases)} cases all four finished ({paired.PAIRED_CONFIDENCE:.0%} paired bootstrap):",
        "| effect | in A [interval] | in B [interval] | B - A [interval] | |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, (metric, scale, q) in EFFECT_METRICS.items():
        a_ref, a_ctrl, b_ref, b_ctrl = (np.array([o[c][metric] for c in cases], dtype=float) for o in ok)

        def stat(x: np.ndarray, axis: int = -1, q: int = q) -> np.ndarray:
            return np.percentile(x, q, axis=axis)

        cells = []
        for ref, ctrl in ((a_ref, a_ctrl), (b_ref, b_ctrl)):
            diff, (low, high) = paired.difference_interval(ref, ctrl, stat)
            verdict = paired.verdict([low, high])
            cells.append(f"{diff * scale:+.3g} [{low * scale:+.3g}, {high * scale:+.3g}] {verdict}")
        change, (low, high) = paired.effect_change_interval((a_ref, a_ctrl, b_ref, b_ctrl), stat)
        kept = "kept" if low <= 0 <= high else "changed"
        cells.append(f"{change * scale:+.3g} [{low * scale:+.3g}, {high * scale:+.3g}]")
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {kept} |")
    return lines


def main() -> None:
    reference_dir, other_dir = Path(sys.argv[1]), Path(sys.argv[2])
    if len(sys.argv) > 4 and sys.argv[3] == "--effect":
        controller = sys.argv[4]
        label = sys.argv[5] if len(sys.argv) > 5 else controller
        print("\n".join(effect_lines(reference_dir, other_dir, controller, label)))
        return
    controller = sys.argv[3] if len(sys.argv) > 3 else "passive"
    reference = case_rows(reference_dir, reference_dir.name, controller)
    other = case_rows(other_dir, other_dir.name, controller)
    drawn = {r["case"]: r["drawn"] for r in reference}
    if any(drawn.get(r["case"], r["drawn"]) != r["drawn"] for r in other):
        sys.exit(f"{other_dir} and {reference_dir} did not draw the same cases")
    cases = {r["case"] for r in other}
    result = paired.paired([r for r in reference if r["case"] in cases] + other, reference_dir.name)
    print("\n".join(paired.table(result)))
    print("\n".join(case_spread([r for r in reference if r["case"] in cases], other)))


if __name__ == "__main__":
    main()
