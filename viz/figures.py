"""Figure scripts (matplotlib, the optional ``figures`` extra), each from saved run data."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def have_matplotlib() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def mr_loops_figure(loops_npz: Path, out_png: Path) -> None:
    """Thesis Fig. 4.7 from a saved ``mr_loops.npz``: force against time, displacement and
    velocity, one line per voltage."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(loops_npz)
    volts = data["volts"]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
    for i, v in enumerate(volts):
        t, x, xd, f = data["time"][i], data["x"][i], data["v"][i], data["force"][i]
        last = t >= t[-1] - 1.0 / float(data["freq_hz"])
        label = f"{v:g} V"
        axes[0].plot(t[last] - t[last][0], f[last], label=label)
        axes[1].plot(x[last] * 100, f[last], label=label)
        axes[2].plot(xd[last] * 100, f[last], label=label)
    for ax, xlabel in zip(axes, ("time [s]", "displacement [cm]", "velocity [cm/s]"), strict=True):
        ax.set_xlabel(xlabel)
        ax.set_ylabel("force [N]")
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    fig.suptitle(
        f"MR damper ({data['params_name']}), x = {float(data['amplitude_m']) * 100:g} cm "
        f"sin(2 pi {float(data['freq_hz']):g} t) — thesis Fig. 4.7"
    )
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
