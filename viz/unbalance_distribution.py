"""The unbalance a distribution leaves (issue 24): a sweep of laundry loads over their lump
seed (``experiments/laundry_distribution_sweep.toml``), each run a tumble, the distribution
ramp and the spin supervisor's plateau, where it estimates the unbalance from the speed
ripple (thesis eq. 3.13) while the drum carries the lumps as the ramp left them.

Each run directory's ``summary.json`` gives the unbalance measured from the lumps at the
moment of the estimate (``unbalance.unbalance_at_estimate_kg_m`` and its axial place,
washsim3d.analysis.sections.unbalance_metrics) and the estimate
(``supervisor.estimated_unbalance_kg_m``). :func:`statistics` summarises them over the seeds,
:func:`figure` draws them.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

AXIAL_FROM_KG_M = 0.05
"""kg m: the figure places an unbalance along the drum from this size on (the axial place is
the first moment over the magnitude, so it runs off as the magnitude goes to 0: 0.02 kg m read
-890 mm, outside the drum)."""

SEED_KEY = "load.lump_seed"
"""The sweep key whose runs this page summarises."""


def sweep_rows(sweep_dir: Path) -> list[dict[str, Any]]:
    """One row per finished run: ``seed``, the other grid keys' values, ``measured_kg_m`` and
    ``axial_m`` (the lumps' unbalance at the estimate), ``estimated_kg_m`` (None where no
    supervisor estimated), ``spin_rpm``."""
    rows = []
    with (sweep_dir / "results.csv").open() as f:
        for r in csv.DictReader(f):
            if r["status"] != "ok":
                continue
            summary = json.loads((sweep_dir / r["run_id"] / "summary.json").read_text())
            measured = summary.get("unbalance") or {}
            decision = summary.get("supervisor") or {}
            if measured.get("unbalance_at_estimate_kg_m") is None:
                continue
            rows.append(
                {
                    "seed": int(float(r[SEED_KEY])),
                    **{k: r[k] for k in r if "." in k and k != SEED_KEY},
                    "measured_kg_m": float(measured["unbalance_at_estimate_kg_m"]),
                    "axial_m": float(measured["unbalance_at_estimate_axial_m"]),
                    "estimated_kg_m": decision.get("estimated_unbalance_kg_m"),
                    "spin_rpm": decision.get("spin_rpm"),
                }
            )
    return rows


def _stats(values: np.ndarray) -> dict[str, float]:
    return {
        "median": float(np.median(values)),
        "p10": float(np.percentile(values, 10)),
        "p90": float(np.percentile(values, 90)),
        "max": float(values.max()),
        "mean": float(values.mean()),
    }


def statistics(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Over the rows (one grid point of the other keys): ``runs``; the magnitude's and the
    axial place's median, p10, p90, max, mean; the estimator's error (estimate - measured):
    mean (its bias), RMS, largest magnitude, and the correlation of estimate and measured."""
    measured = np.array([r["measured_kg_m"] for r in rows], dtype=float)
    axial = np.array([r["axial_m"] for r in rows], dtype=float)
    out: dict[str, Any] = {"runs": len(rows), "magnitude_kg_m": _stats(measured), "axial_m": _stats(axial)}
    pairs = [(r["estimated_kg_m"], r["measured_kg_m"]) for r in rows if r["estimated_kg_m"] is not None]
    if len(pairs) >= 2:
        est, true = (np.array(v, dtype=float) for v in zip(*pairs, strict=True))
        error = est - true
        out["estimator"] = {
            "runs": len(pairs),
            "bias_kg_m": float(error.mean()),
            "rms_error_kg_m": float(np.sqrt(np.mean(error**2))),
            "max_abs_error_kg_m": float(np.abs(error).max()),
            "correlation": (
                float(np.corrcoef(est, true)[0, 1]) if np.std(est) > 0 and np.std(true) > 0 else None
            ),
        }
    return out


def groups(rows: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """The rows by the other grid keys' values (``key = value, ...``; one group "" if none)."""
    out: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        label = ", ".join(f"{k} = {v}" for k, v in r.items() if "." in k)
        out.setdefault(label, []).append(r)
    return out


def table(rows: list[dict[str, Any]]) -> list[str]:
    """Markdown lines: a row per group of the statistics (kg m, mm)."""
    lines = [
        "| load | runs | m_u median / p10 / p90 / max [kg m] | axial median / p10 / p90 [mm]"
        " | estimate - measured: bias / RMS / max [kg m] |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for label, mine in groups(rows).items():
        s = statistics(mine)
        m, a = s["magnitude_kg_m"], s["axial_m"]
        e = s.get("estimator")
        error = "-"
        if e:
            error = f"{e['bias_kg_m']:+.3f} / {e['rms_error_kg_m']:.3f} / {e['max_abs_error_kg_m']:.3f}"
        lines.append(
            f"| {label or 'the base load'} | {s['runs']} | {m['median']:.3f} / {m['p10']:.3f}"
            f" / {m['p90']:.3f} / {m['max']:.3f} | {a['median'] * 1e3:+.0f} / {a['p10'] * 1e3:+.0f}"
            f" / {a['p90'] * 1e3:+.0f} | {error} |"
        )
    return lines


def figure(rows: list[dict[str, Any]], out_png: Path, *, title: str) -> Path:
    """Three panels: the magnitude's histogram, magnitude against axial place, and the
    estimate against the measured unbalance (with the line estimate = measured)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (hist, place, est) = plt.subplots(1, 3, figsize=(14, 5), constrained_layout=True)
    several = len(groups(rows)) > 1
    bins = np.linspace(0.0, max(0.05, max(r["measured_kg_m"] for r in rows) * 1.05), 16)
    for label, mine in groups(rows).items():
        measured = np.array([r["measured_kg_m"] for r in mine])
        axial = np.array([r["axial_m"] for r in mine]) * 1e3
        # the legend names a group by its values (machine.set. dropped: the keys stay readable)
        name = f"{label.replace('machine.set.', '') or 'base load'} ({len(mine)} seeds)"
        # several groups: outlines on the same bins, so that no group hides another
        hist.hist(measured, bins=bins, histtype="step" if several else "bar", lw=1.5, alpha=0.8, label=name)
        placed = measured >= AXIAL_FROM_KG_M  # a near-zero unbalance has no axial place to speak of
        place.plot(axial[placed], measured[placed], "o", ms=4, label=name)
        pairs = [(r["measured_kg_m"], r["estimated_kg_m"]) for r in mine if r["estimated_kg_m"] is not None]
        if pairs:
            est.plot(*zip(*pairs, strict=True), "o", ms=4, label=name)
    top = max(max(r["measured_kg_m"] for r in rows), max((r["estimated_kg_m"] or 0.0) for r in rows))
    est.plot([0, top], [0, top], "k--", lw=0.8, label="estimate = measured")
    hist.set(xlabel="unbalance m_u at the estimate [kg m]", ylabel="runs (seeds)")
    place.set(
        xlabel=f"its axial place from the drum's middle [mm] (+: front; m_u >= {AXIAL_FROM_KG_M:g} kg m)",
        ylabel="m_u [kg m]",
    )
    est.set(xlabel="measured from the lumps [kg m]", ylabel="the ripple estimator's [kg m]")
    for ax in (hist, place, est):
        ax.grid(True, alpha=0.3)
    # one legend under the panels, where it covers no point
    handles, labels = est.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(3, len(labels)), fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.savefig(out_png, dpi=120)
    plt.close(fig)
    return out_png
