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
    fig, ax = plt.subplots(figsize=(8.5, 6), constrained_layout=True)
    walks = [s["walk_p90_m"] * 1e3 for s in points]
    amps = [s["peak_amplitude_p90_m"] * 1e3 for s in points]
    ax.scatter(amps, walks, s=40, zorder=3)
    # the Pareto front among the controllers that spin as fast as any (a supervisor that
    # refuses spins trades the spin speed, which this plane does not show: its label does)
    spins = [s.get("spin_rpm_mean") for s in points]
    fastest = max((v for v in spins if v is not None), default=None)
    full = [i for i, v in enumerate(spins) if fastest is None or v is None or v >= 0.99 * fastest]
    front = [full[i] for i in pareto_front([amps[i] for i in full], [walks[i] for i in full])]
    if len(front) > 1:  # the non-dominated controllers, joined in amplitude order
        where = f" at {fastest:.0f} rpm" if fastest else ""
        ax.plot([amps[i] for i in front], [walks[i] for i in front], "--", color="C1", zorder=2,
                label=f"Pareto front of the controllers that spin{where}")  # fmt: skip
        ax.legend(loc="upper left", fontsize=8)
    positive = [w for w in walks if w > 0]
    if positive and max(positive) / min(positive) > 30 and len(positive) == len(walks):
        ax.set_yscale("log")
    ax.margins(x=0.2, y=0.1)  # room for the labels
    ax.set_xlabel("p90 peak tub amplitude over the cases [mm]")
    ax.set_ylabel("p90 walk over the cases [mm]")
    ax.set_title(title)
    fig.canvas.draw()  # the layout first, then hold it: the labels' boxes are where they are drawn
    fig.set_layout_engine("none")
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)  # a label stays inside the axes
    boxes: list[Any] = []
    # where a label may go, in order: right above, right below, left above, left below, then further out
    spots = [(5, 4, "left"), (5, -10, "left"), (-5, 4, "right"), (-5, -10, "right")]
    spots += [
        (dx, dy + sign * 11 * k, ha) for k in range(1, 4) for sign in (1, -1) for dx, dy, ha in spots[:2]
    ]
    for s, x, y, spin in zip(points, amps, walks, spins, strict=True):
        notes = [f"{len(s['stopped'])} stopped"] if s["stopped"] else []
        if fastest and spin is not None and spin < 0.99 * fastest:
            notes.append(f"mean spin {spin:.0f} rpm")
        label = s["controller"] + (f" ({', '.join(notes)})" if notes else "")
        for dx, dy, ha in spots:  # the first spot whose box overlaps no label placed before
            text = ax.annotate(label, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=8, ha=ha)
            box = text.get_window_extent(renderer)
            inside = frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
            if inside and not any(box.overlaps(b) for b in boxes):
                break
            text.remove()
        else:  # no free spot: overlapping beats a point without its name
            dx, dy, ha = spots[0]
            text = ax.annotate(label, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=8, ha=ha)
            box = text.get_window_extent(renderer)
        boxes.append(box)
    ax.grid(True, alpha=0.3)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def pareto_front(xs: list[float], ys: list[float]) -> list[int]:
    """Indices of the points no other point beats in both x and y (lower is better; a tie in
    one and lower in the other beats), in increasing x."""
    front = [
        i
        for i in range(len(xs))
        if not any(
            xs[j] <= xs[i] and ys[j] <= ys[i] and (xs[j] < xs[i] or ys[j] < ys[i]) for j in range(len(xs))
        )
    ]
    return sorted(front, key=lambda i: (xs[i], ys[i]))
