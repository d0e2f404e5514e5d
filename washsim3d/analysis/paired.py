"""Paired comparison of two controllers on the same ensemble cases (issue 23, item 1).

The walk differs from case to case by orders of magnitude, so every controller's p90 over a
few dozen cases is wide. But two controllers run on the same cases (the same drawn unbalance,
floor and machine spread) are paired: case by case their walks share that spread. The walk of
a case is not chaotic (a 1e-8 change of g moves no held-out case's walk by more than 20 nm:
docs/topics/ensembles.md), so a paired difference is the controllers' own effect, case by
case, and a tiny one can be called better or worse (read the interval's size, not the verdict
alone). So the difference of a statistic (p90 walk, median walk, p90 amplitude, mean strikes,
p90 spin force) is bootstrapped with the cases resampled jointly
(``scipy.stats.bootstrap(..., paired=True)``), and the per-case walks are tested with the
exact sign test (``scipy.stats.binomtest``) and the Wilcoxon signed-rank test
(``scipy.stats.wilcoxon``). Every metric here is better lower; a metric's verdict is
``better`` where the whole interval of (controller - reference) lies below 0, ``worse`` where
it lies above, ``no detectable difference`` otherwise, at :data:`PAIRED_CONFIDENCE`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

PAIRED_CONFIDENCE = 0.95
"""Two-sided confidence of every paired interval (and so of each verdict: a controller equal to
the reference is called better or worse on one metric in about 5 % of ensembles)."""
PAIRED_RESAMPLES = 4000
PAIRED_SEED = 23
"""The bootstrap's resamples and seed: fixed, so the same cases give the same interval."""

VERDICTS = ("better", "worse", "no detectable difference")


def _p90(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.percentile(x, 90, axis=axis)


def _median(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.median(x, axis=axis)


def _mean(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.mean(x, axis=axis)


PAIRED_METRICS: dict[str, tuple[str, Callable[..., np.ndarray]]] = {
    "walk_p90_diff_m": ("walk_m", _p90),
    "walk_median_diff_m": ("walk_m", _median),
    "peak_amplitude_p90_diff_m": ("max_tub_amplitude_m", _p90),
    "strikes_mean_diff": ("strike_count", _mean),
    "spin_f_ver_p90_diff_n": ("f_ver_spin_n", _p90),
}
"""Each paired key: (the case row's metric, the statistic whose difference is taken)."""

KEYS = (
    "reference",
    "paired_cases",
    "confidence",
    *(k for key in PAIRED_METRICS for k in (key, key.replace("_diff", "_diff_ci"))),
    "improved_fraction",
    "sign_test_p",
    "wilcoxon_p",
    "verdict",
)
"""The keys :func:`merge` adds to a controller's statistics (the reference's row: ``reference``)."""


def difference_interval(
    reference: np.ndarray,
    other: np.ndarray,
    statistic: Callable[..., np.ndarray],
    *,
    confidence: float = PAIRED_CONFIDENCE,
) -> tuple[float, list[float]]:
    """stat(other) - stat(reference) and its paired percentile-bootstrap interval [low, high]
    at ``confidence`` (the cases resampled jointly). Both arrays are per case, in the same
    case order, at least 2 long."""
    diff = float(statistic(other) - statistic(reference))
    if np.array_equal(reference, other) or (np.ptp(reference) == 0 and np.ptp(other) == 0):
        return diff, [diff, diff]  # every resample gives the same difference
    from scipy.stats import bootstrap

    result = bootstrap(
        (reference, other),
        lambda a, b, axis: statistic(b, axis=axis) - statistic(a, axis=axis),
        paired=True,
        vectorized=True,
        confidence_level=confidence,
        n_resamples=PAIRED_RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(PAIRED_SEED),
    )
    return diff, [float(result.confidence_interval.low), float(result.confidence_interval.high)]


def effect_change_interval(
    samples: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    statistic: Callable[..., np.ndarray],
    *,
    confidence: float = PAIRED_CONFIDENCE,
) -> tuple[float, list[float]]:
    """How a controller's effect changes between two setups of the same cases (another
    physics step, say): ``samples`` = (reference and controller in setup A, reference and
    controller in setup B), per case, in the same case order. Returns
    [stat(B ctrl) - stat(B ref)] - [stat(A ctrl) - stat(A ref)] and its percentile-bootstrap
    interval with all four resampled jointly by case: an interval holding 0 means the setup
    does not detectably change the controller's effect (its verdict's number)."""
    a_ref, a_ctrl, b_ref, b_ctrl = (np.asarray(x, dtype=float) for x in samples)

    def change(w: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray, axis: int = -1) -> np.ndarray:
        return (statistic(z, axis=axis) - statistic(y, axis=axis)) - (
            statistic(x, axis=axis) - statistic(w, axis=axis)
        )

    value = float(change(a_ref, a_ctrl, b_ref, b_ctrl))
    from scipy.stats import bootstrap

    result = bootstrap(
        (a_ref, a_ctrl, b_ref, b_ctrl),
        change,
        paired=True,
        vectorized=True,
        confidence_level=confidence,
        n_resamples=PAIRED_RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(PAIRED_SEED),
    )
    return value, [float(result.confidence_interval.low), float(result.confidence_interval.high)]


def verdict(interval: list[float]) -> str:
    """``better`` / ``worse`` / ``no detectable difference`` for a lower-is-better metric's
    interval of (controller - reference)."""
    low, high = interval
    if high < 0:
        return "better"
    if low > 0:
        return "worse"
    return "no detectable difference"


def sign_tests(reference: np.ndarray, other: np.ndarray) -> dict[str, float | None]:
    """The fraction of cases where ``other`` is strictly lower, the exact two-sided sign test's
    p-value over the cases that differ, and the two-sided Wilcoxon signed-rank p-value (None
    where every case ties)."""
    from scipy.stats import binomtest, wilcoxon

    d = other - reference
    lower, higher = int(np.sum(d < 0)), int(np.sum(d > 0))
    fraction = lower / d.size if d.size else None
    if lower + higher == 0:
        return {"improved_fraction": fraction, "sign_test_p": None, "wilcoxon_p": None}
    return {
        "improved_fraction": fraction,
        "sign_test_p": float(binomtest(lower, lower + higher, 0.5).pvalue),
        "wilcoxon_p": float(wilcoxon(d[d != 0]).pvalue),
    }


def paired(
    rows: list[dict[str, Any]], reference: str, *, confidence: float = PAIRED_CONFIDENCE
) -> list[dict[str, Any]]:
    """For every controller of the case ``rows`` (evaluate.case_rows) but ``reference`` (a
    controller label among them), on the cases both finished: ``reference``,
    ``paired_cases``, each :data:`PAIRED_METRICS` key with its ``..._ci`` interval,
    ``improved_fraction``, ``sign_test_p``, ``wilcoxon_p`` (on the per-case walk) and
    ``verdict`` (metric key -> verdict), ``confidence``. Fewer than 2 shared cases: the
    values are None."""
    labels = list(dict.fromkeys(r["controller"] for r in rows))
    by_case = {
        label: {r["case"]: r for r in rows if r["controller"] == label and r["status"] == "ok"}
        for label in labels
    }
    out = []
    for label in labels:
        if label == reference:
            continue
        cases = sorted(set(by_case[label]) & set(by_case[reference]))
        entry: dict[str, Any] = {
            "controller": label,
            "reference": reference,
            "paired_cases": len(cases),
            "confidence": confidence,
        }
        verdicts: dict[str, str | None] = {}
        for key, (metric, statistic) in PAIRED_METRICS.items():
            ref = [by_case[reference][c].get(metric) for c in cases]
            mine = [by_case[label][c].get(metric) for c in cases]
            usable = [(a, b) for a, b in zip(ref, mine, strict=True) if a is not None and b is not None]
            if len(usable) < 2:
                entry[key], entry[key.replace("_diff", "_diff_ci")], verdicts[key] = None, None, None
                continue
            a, b = (np.array(v, dtype=float) for v in zip(*usable, strict=True))
            diff, interval = difference_interval(a, b, statistic, confidence=confidence)
            entry[key], entry[key.replace("_diff", "_diff_ci")] = diff, interval
            verdicts[key] = verdict(interval)
        walks = [(by_case[reference][c]["walk_m"], by_case[label][c]["walk_m"]) for c in cases]
        if len(walks) >= 2:
            a, b = (np.array(v, dtype=float) for v in zip(*walks, strict=True))
            entry.update(sign_tests(a, b))
        else:
            entry.update({"improved_fraction": None, "sign_test_p": None, "wilcoxon_p": None})
        entry["verdict"] = verdicts
        out.append(entry)
    return out


def merge(stats: list[dict[str, Any]], results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``stats`` (evaluate.statistics) with each controller's :func:`paired` keys beside its own
    (the reference's row gets ``reference`` only)."""
    by_label = {r["controller"]: r for r in results}
    reference = results[0]["reference"] if results else None
    out = []
    for s in stats:
        extra = {k: v for k, v in by_label.get(s["controller"], {}).items() if k != "controller"}
        out.append({**s, "reference": reference, **extra})
    return out


def table(results: list[dict[str, Any]]) -> list[str]:
    """The lines ``evaluate`` prints for the paired comparison (mm)."""
    if not results:
        return []

    def mm(v: float | None) -> str:
        return "-" if v is None else f"{v * 1e3:+.2f}"

    reference, confidence = results[0]["reference"], results[0]["confidence"]
    lines = [
        f"paired against {reference} ({confidence:.1%} bootstrap intervals of controller"
        f" - {reference}, the cases resampled jointly; lower is better):"
    ]
    for r in results:
        ci = r.get("walk_p90_diff_ci_m")
        interval = f"[{mm(ci[0])}, {mm(ci[1])}]" if ci else "-"
        fraction = "-" if r["improved_fraction"] is None else f"{r['improved_fraction']:.0%}"
        sign = "-" if r["sign_test_p"] is None else f"{r['sign_test_p']:.3f}"
        wil = "-" if r["wilcoxon_p"] is None else f"{r['wilcoxon_p']:.3f}"
        lines.append(
            f"  {r['controller']}: {r['paired_cases']} cases,"
            f" walk p90 {mm(r['walk_p90_diff_m'])} mm {interval}"
            f" ({r['verdict'].get('walk_p90_diff_m')}), walks less in {fraction} (sign test p {sign},"
            f" Wilcoxon p {wil})"
        )
        others = [
            f"{key.removesuffix('_diff_m').removesuffix('_diff_n').removesuffix('_diff')}: {v}"
            for key, v in r["verdict"].items()
            if key != "walk_p90_diff_m" and v is not None
        ]
        if others:
            lines.append("    " + "; ".join(others))
    return lines
