"""Figures of ensemble evaluations (washsim3d.studies.evaluate): matplotlib, written as PNG."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def walk_amplitude_figure(stats: list[dict[str, Any]], out_png: Path, *, title: str) -> Path | None:
    """p90 walk against p90 peak tub amplitude, one point per controller (``statistics`` rows
    of washsim3d.studies.evaluate); controllers without an "ok" case are left out (None: none had one).
    The walk axis is logarithmic where the walks span more than a factor of 30."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = [s for s in stats if s["walk_p90_m"] is not None and s["peak_amplitude_p90_m"] is not None]
    if not points:
        return None
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    walks = [s["walk_p90_m"] * 1e3 for s in points]
    amps = [s["peak_amplitude_p90_m"] * 1e3 for s in points]
    ax.scatter(amps, walks, s=40, zorder=3)
    placed: list[tuple[float, float]] = []
    for s, x, y in zip(points, amps, walks, strict=True):
        note = f" ({len(s['stopped'])} stopped)" if s["stopped"] else ""
        # points whose labels would overlap (within 3 mm and 15 % of walk) get them stacked
        near = sum(1 for px, py in placed if abs(px - x) < 3.0 and abs(py - y) <= 0.15 * max(py, y))
        placed.append((x, y))
        label, offset = f"{s['controller']}{note}", (5, 4 - 11 * near)
        ax.annotate(label, (x, y), xytext=offset, textcoords="offset points", fontsize=9)
    positive = [w for w in walks if w > 0]
    if positive and max(positive) / min(positive) > 30 and len(positive) == len(walks):
        ax.set_yscale("log")
    ax.set_xlabel("p90 peak tub amplitude over the cases [mm]")
    ax.set_ylabel("p90 walk over the cases [mm]")
    ax.margins(x=0.2, y=0.1)  # room for the labels
    ax.grid(True, alpha=0.3)
    ax.set_title(title)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png
