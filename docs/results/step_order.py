"""The order at which a held-out case's walk converges with the physics step: the same drawn
cases, the same foot, at three steps halving one another (issue 23, docs/topics/physics-step.md).

    .venv/bin/python docs/results/step_order.py FINE_DIR MIDDLE_DIR COARSE_DIR [TOP]

Each directory is a ``washsim3d evaluate`` output of passive on the same ensemble at steps
h/2, h and 2h (``runs/evaluate_held_out_step0125_dampratio1``,
``runs/evaluate_held_out_dampratio1``, ``runs/evaluate_held_out_step05``). For every case that
walks at least 1 mm at some step it takes q = (w(2h) - w(h)) / (w(h) - w(h/2)): a method of
order p gives q = 2^p, so first order gives 2. It prints the TOP (default 12) largest walkers
and the median of q over all walking cases whose walk is monotone in the step, and, for first
order, the walk's error at h (w(h) - w_0, with w_0 = 2 w(h/2) - w(h) Richardson's zero-step
value) relative to w_0. Last, where in the program the step's error sits: each segment's own
walk (``walk_by_segment`` of the runs' ``summary.json``) summed over the walking cases at
each step, and the share of the whole change from h/2 to 2h that the segment carries.
"""

from __future__ import annotations

import csv
import json
import re
import sys
from pathlib import Path

import numpy as np

VISIBLE_WALK_M = 1e-3
"""A walk an engineer sees (1 mm), as docs/results/pair_evaluations.py counts it."""


def walks(directory: Path) -> dict[int, float]:
    """Passive's walk by case (m) of an evaluation, the finished cases only."""
    with open(directory / "evaluate.csv") as file:
        return {
            int(r["case"]): float(r["walk_m"])
            for r in csv.DictReader(file)
            if r["controller"] == "passive" and r["status"] == "ok"
        }


def segment_walks(directory: Path) -> dict[int, list[dict[str, object]]]:
    """Passive's ``walk_by_segment`` by case (each run directory's ``summary.json``)."""
    out = {}
    for summary in directory.glob("passive-*__c*/summary.json"):
        case = re.search(r"__c(\d+)_", summary.parent.name)
        data = json.loads(summary.read_text())
        if case and data.get("status") == "ok":
            out[int(case.group(1))] = data["walk_by_segment"]
    return out


def by_segment(directories: list[Path], cases: list[int]) -> None:
    """The table of where the step's error sits: segment walks summed over ``cases``."""
    runs = [segment_walks(d) for d in directories]
    cases = [c for c in cases if all(c in r for r in runs)]
    segments = runs[0][cases[0]]
    walk = [[[r[c][i]["walk_m"] for c in cases] for i in range(len(segments))] for r in runs]
    sums = np.array(walk).sum(axis=2)  # (step, segment)
    change = sums[2] - sums[0]
    print(f"\nsegment walks summed over the {len(cases)} walking cases (mm)")
    print("| segment | speeds [rpm] | at h/2 | at h | at 2h | share of the change h/2 -> 2h |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for i, seg in enumerate(segments):
        speeds = f"{seg['speed_rpm_min']:.0f}-{seg['speed_rpm_max']:.0f}"
        walk = " | ".join(f"{1e3 * sums[k, i]:.1f}" for k in range(3))
        share = f"{100 * change[i] / change.sum():+.0f} %" if change.sum() else "-"
        print(f"| {i} {seg['kind']} {seg['start_s']:g}-{seg['end_s']:g} s | {speeds} | {walk} | {share} |")


def main() -> None:
    fine, middle, coarse = (walks(Path(d)) for d in sys.argv[1:4])
    top = int(sys.argv[4]) if len(sys.argv) > 4 else 12
    cases = sorted(set(fine) & set(middle) & set(coarse))
    seen = [c for c in cases if max(fine[c], middle[c], coarse[c]) >= VISIBLE_WALK_M]
    rows = []
    for c in seen:
        w1, w2, w4 = fine[c], middle[c], coarse[c]
        monotone = (w4 - w2) * (w2 - w1) > 0
        q = (w4 - w2) / (w2 - w1) if monotone else float("nan")
        w0 = 2.0 * w1 - w2
        rows.append((c, w1, w2, w4, monotone, q, (w2 - w0) / w0 if w0 > 0 else float("nan")))
    print(f"{len(cases)} cases at all three steps, {len(seen)} walking >= {VISIBLE_WALK_M * 1e3:g} mm")
    print("| case | walk at h/2 [mm] | at h [mm] | at 2h [mm] | q | error at h (first order) |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for c, w1, w2, w4, monotone, q, err in sorted(rows, key=lambda r: -r[2])[:top]:
        q_text = f"{q:.2f}" if monotone else "not monotone"
        walk = " | ".join(f"{w * 1e3:.1f}" for w in (w1, w2, w4))
        print(f"| c{c:03d} | {walk} | {q_text} | {100 * err:+.1f} % |")
    mono = [r for r in rows if r[4]]
    qs = np.array([r[5] for r in mono])
    big = [r for r in mono if r[2] >= 0.01]  # the walks of 10 mm and more
    print(
        f"monotone in the step: {len(mono)} of {len(rows)} walking cases; median q {np.median(qs):.2f}"
        f" (quartiles {np.percentile(qs, 25):.2f}, {np.percentile(qs, 75):.2f})"
    )
    if big:
        errors = np.array([r[6] for r in big])
        print(
            f"the {len(big)} monotone cases walking >= 10 mm at h: median q"
            f" {np.median([r[5] for r in big]):.2f}; error at h (first order) median"
            f" {100 * np.median(errors):+.1f} %, range {100 * errors.min():+.1f} to"
            f" {100 * errors.max():+.1f} %"
        )
    by_segment([Path(d) for d in sys.argv[1:4]], seen)


if __name__ == "__main__":
    main()
