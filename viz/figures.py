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


def walk_map_figure(results_csv: Path, out_png: Path, *, base) -> Path:  # noqa: ANN001
    """3D walk distance over (unbalance, spin speed) from a sweep's results.csv, with the
    SDOF twin's F_rsf = 0 line (eq. 2.14): above it the SDOF predicts sliding."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from washsim3d import sdof

    rows = list(csv.DictReader(results_csv.open()))
    ok = [r for r in rows if r["status"] == "ok"]
    unbalance = sorted({float(r["load.unbalance_kg"]) for r in ok})
    speeds = sorted({float(r["program.spin_rpm"]) for r in ok})
    grid = np.full((len(unbalance), len(speeds)), np.nan)
    for r in ok:
        grid[unbalance.index(float(r["load.unbalance_kg"])), speeds.index(float(r["program.spin_rpm"]))] = (
            float(r["walk_m"]) * 1e3
        )
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    mesh = ax.pcolormesh(speeds, unbalance, grid, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="3D walk over the program [mm]")
    params = base.params
    radius = params.load.unbalance_radius
    line_speeds = np.linspace(50.0, max(speeds) * 1.05, 300)
    unit = params.to_sdof()
    f_ver_per_mu = np.array([sdof.vertical_force(w * sdof.RPM, unit) / unit.unbalance for w in line_speeds])
    # F_rsf = mu W - 0.25 m_u T(w) = 0  ->  m_u = mu W / (0.25 T(w)); m_u / r is the mass
    critical = unit.friction * unit.machine_mass * unit.gravity / (unit.horizontal_ratio * f_ver_per_mu) / radius
    ax.plot(line_speeds, critical, "w--", label="SDOF F_rsf = 0 (eq. 2.14)")
    ax.set_xlabel("spin speed [rpm]")
    ax.set_ylabel(f"unbalance mass at r = {radius:g} m [kg]")
    ax.set_ylim(min(unbalance) * 0.9, max(unbalance) * 1.1)
    ax.legend(loc="upper right")
    ax.set_title(f"walk map: {base.name}, mu = {params.floor.friction:g}")
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png
