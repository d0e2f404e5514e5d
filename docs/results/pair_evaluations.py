"""Pair two evaluations of the same drawn cases, case by case: passive in one directory
against passive in another (another physics step, say), with :func:`washsim3d.analysis.paired.paired`.

    .venv/bin/python docs/results/pair_evaluations.py REFERENCE_DIR OTHER_DIR [CONTROLLER]

Each directory is a ``washsim3d evaluate`` output (its ``evaluate.csv``). The cases are paired
by index; their drawn values must agree (the same ensemble seed and ranges), else it stops.
Below the paired table it prints how far the walks land apart case by case (:func:`case_spread`):
what tells a step error or a chaotic walk (large differences on single cases) from a small
systematic shift (all of them small).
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


def main() -> None:
    reference_dir, other_dir = Path(sys.argv[1]), Path(sys.argv[2])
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
