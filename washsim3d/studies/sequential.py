"""``washsim3d evaluate --cases auto``: add seeded batches of cases until the paired comparison
answers (issue 23, item 2).

Case ``i`` of an ensemble is drawn from its own generator (``default_rng([seed, i])``), so a
larger case count extends the same cases, and the runs already finished are kept: each batch
runs only the new cases, for every controller alike. After each batch every controller is
paired with the reference (:mod:`washsim3d.analysis.paired`) and stops at the first look where
its interval of the p90-walk difference excludes zero (``excludes zero``) or is narrower than
``resolution_m`` on each side (``resolution``); the evaluation ends when every controller has
stopped, or at ``max_cases`` (``max cases`` for those still open).

Looking after every batch would inflate the error rate of one fixed-size test, so each look
uses the Bonferroni level 1 - (1 - confidence) / K, K the number of looks the plan allows
(:func:`planned_looks`): a controller equal to the reference is then called different, at any
look, with probability at most 1 - confidence.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from washsim3d.analysis import paired
from washsim3d.errors import InputError

STOP_REASONS = ("excludes zero", "resolution", "max cases")
DEFAULT_BATCH = 8
DEFAULT_MAX_CASES = 128
DEFAULT_RESOLUTION_M = 5e-3
"""m: the half-width of the p90-walk difference's interval below which more cases are not worth
running (the designed machine's walk bar is 1 mm, docs/topics/designed-machine.md; 5 mm is a
tenth of the passive p90 on realistic loads)."""


def planned_looks(batch: int, max_cases: int) -> int:
    """How many looks a plan of ``batch`` cases at a time up to ``max_cases`` takes."""
    return math.ceil(max_cases / batch)


def look_confidence(confidence: float, looks: int) -> float:
    """The per-look confidence that keeps ``confidence`` over ``looks`` looks (Bonferroni)."""
    return 1.0 - (1.0 - confidence) / looks


def stop_reason(result: dict[str, Any], resolution_m: float) -> str | None:
    """Why a controller's paired result answers (``excludes zero``, ``resolution``) or None."""
    ci = result.get("walk_p90_diff_ci_m")
    if ci is None:
        return None
    if ci[1] < 0 or ci[0] > 0:
        return "excludes zero"
    if (ci[1] - ci[0]) / 2 < resolution_m:
        return "resolution"
    return None


def check_plan(batch: int, max_cases: int, resolution_m: float) -> None:
    """Refuse a plan that cannot run (one line naming the option)."""
    if not 2 <= batch:
        raise InputError("--batch", batch, "a whole number >= 2 (a paired interval needs 2 cases)")
    if max_cases < batch:
        raise InputError("--max-cases", max_cases, f"a whole number >= --batch ({batch})")
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise InputError("--resolution-mm", resolution_m * 1e3, "a number > 0 mm")


def run_auto(
    path: str | Path,
    controllers: str,
    reference: str,
    out: Path | None,
    *,
    seed: int | None = None,
    batch: int = DEFAULT_BATCH,
    max_cases: int = DEFAULT_MAX_CASES,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    run: Callable[..., list[dict[str, Any]]] | None = None,
    say: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Evaluate ``controllers`` against ``reference`` on growing batches of the ensemble at
    ``path`` (module docstring). ``run(ensemble, entries, out)`` runs the entries on the
    ensemble's cases and returns the case rows (default: :func:`evaluate.run_entries`).
    Returns ``ensemble``, ``entries``, ``out``, ``rows``, ``paired`` (the last look's results,
    each with ``stopped``: reason, and ``stopped_at_cases``), ``confidence`` (per look) and
    ``looks``."""
    from washsim3d.inputs.ensemble import load_ensemble
    from washsim3d.studies import evaluate

    check_plan(batch, max_cases, resolution_m)
    looks = planned_looks(batch, max_cases)
    confidence = look_confidence(paired.PAIRED_CONFIDENCE, looks)
    run = run or evaluate.run_entries
    stopped: dict[str, tuple[str, int]] = {}
    # every case the plan may run, drawn and validated once; each look takes the first n
    planned = load_ensemble(path, seed=seed, cases=max_cases, say=say)
    entries, label = evaluate.with_reference(controllers, reference, planned)  # once: a design per kind
    n = batch
    while True:
        ensemble = dataclasses.replace(planned, cases=planned.cases[:n])
        if out is None:
            out = Path("runs") / f"evaluate_{ensemble.name}_s{ensemble.seed}"
        rows = run(ensemble, entries, out)
        results = paired.paired(rows, label, confidence=confidence)
        for r in results:
            reason = stop_reason(r, resolution_m)
            if reason and r["controller"] not in stopped:
                stopped[r["controller"]] = (reason, n)
        open_ = [r["controller"] for r in results if r["controller"] not in stopped]
        if not open_ or n >= max_cases:
            for name in open_:
                stopped[name] = ("max cases", n)
            break
        if say:
            say(f"{n} cases: {', '.join(open_)} not answered yet; {min(n + batch, max_cases)} next")
        n = min(n + batch, max_cases)
    for r in results:
        r["stopped"], r["stopped_at_cases"] = stopped[r["controller"]]
    return {
        "ensemble": ensemble,
        "entries": entries,
        "out": out,
        "rows": rows,
        "paired": results,
        "confidence": confidence,
        "looks": looks,
    }
