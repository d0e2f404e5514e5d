"""Figure scripts (matplotlib, the optional ``figures`` extra), each from saved run data."""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from washsim3d.errors import InputError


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
    SDOF twin's F_rsf = 0 line (eq. 2.14, :func:`washsim3d.sdof.critical_unbalance` on the one
    twin, the describing function for friction dampers): above it the SDOF predicts sliding."""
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
    twin = params.to_sdof()
    # the m_u at which the SDOF twin's F_rsf (eq. 2.14; the describing function for friction
    # dampers, whose F_ver is not linear in m_u) is 0, per speed; m_u / r is the mass
    critical = np.array([sdof.critical_unbalance(w * sdof.RPM, twin) for w in line_speeds]) / radius
    ax.plot(line_speeds, critical, "w--", label="SDOF F_rsf = 0 (eq. 2.14): slides above")
    ax.set_xlabel("spin speed [rpm]")
    ax.set_ylabel(f"unbalance mass at r = {radius:g} m [kg]")
    top = max(unbalance) * 1.1
    ax.set_ylim(min(unbalance) * 0.9, top)
    step = (speeds[1] - speeds[0]) / 2 if len(speeds) > 1 else 50.0
    ax.set_xlim(speeds[0] - step, speeds[-1] + step)
    inside = (line_speeds >= speeds[0] - step) & (line_speeds <= speeds[-1] + step)
    lowest = float(critical[inside].min()) if inside.any() else float("inf")
    if lowest > top:  # say so rather than draw an empty legend entry
        ax.text(
            0.02,
            0.97,
            f"SDOF predicts no sliding here: F_rsf = 0 needs >= {lowest:.1f} kg",
            transform=ax.transAxes,
            va="top",
            color="w",
        )
    else:
        ax.legend(loc="upper right")
    ax.set_title(f"walk map: {base.name}, mu = {params.floor.friction:g}")
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


# --- the thesis's SDOF figures and their 3D counterparts ------------------------------------


def sdof_figure_data(path: Path) -> Path:
    """Compute every SDOF curve the thesis figures show and save them (npz); the figures are
    drawn from this file."""
    from washsim3d import sdof
    from washsim3d.machine.params import SdofParams

    p = SdofParams()
    rpm = np.linspace(10.0, 1400.0, 1400)
    w = rpm * sdof.RPM
    data: dict[str, np.ndarray] = {"rpm": rpm}
    for k in (8000.0, 16000.0, 32000.0):
        q = SdofParams(stiffness=k)
        twin = sdof.steady_state(w, q)
        data[f"x_k{k:.0f}"] = twin.amplitude_m
        data[f"frsf_k{k:.0f}"] = twin.f_rsf_n
    for c in (515.0, 750.0, 1000.0):
        q = SdofParams(damping=c)
        twin = sdof.steady_state(w, q)
        data[f"x_c{c:.0f}"] = twin.amplitude_m
        data[f"frsf_c{c:.0f}"] = twin.f_rsf_n
        data[f"fhor_c{c:.0f}"] = p.horizontal_ratio * twin.f_ver_n
    optimum = sdof.optimum_damping(w, p)
    data["c_opt"] = optimum
    at_optimum = [sdof.steady_state(wi, SdofParams(damping=ci)) for wi, ci in zip(w, optimum, strict=True)]
    data["x_opt"] = np.array([s.amplitude_m for s in at_optimum])
    data["frsf_opt"] = np.array([s.f_rsf_n for s in at_optimum])
    r = np.linspace(0.0, 5.0, 500)
    data["r"] = r
    for zeta in (0.1, 0.261, 0.5, 1.0):
        data[f"h_z{zeta:g}"] = sdof.dynamic_factor(r, zeta)
    for speed in (180.0, 600.0):
        traj = sdof.integrate(p, omega=speed * sdof.RPM, duration=3.0)
        data[f"t_{speed:.0f}"] = traj.time
        data[f"xt_{speed:.0f}"] = traj.displacement
        force = -traj.suspension_force  # c x' + k x, the force into the base
        data[f"frsft_{speed:.0f}"] = sdof.sliding_margin(np.abs(force), p)
    np.savez_compressed(path, **data)
    return path


def _plot(
    out: Path,
    name: str,
    title: str,
    xlabel: str,
    ylabel: str,
    curves: list[tuple],
    *,
    hline: float | None = None,
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    for x, y, label in curves:
        ax.plot(x, y, label=label)
    if hline is not None:
        ax.axhline(hline, color="k", lw=0.8)
    ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend()
    path = out / f"{name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def thesis_figures(data_path: Path, out: Path) -> list[Path]:
    """Figs. 2.6, 2.10-2.14, 3.1, 5.1-5.2 of the thesis, from :func:`sdof_figure_data`."""
    d = np.load(data_path)
    rpm = d["rpm"]
    made = [
        _plot(
            out,
            "fig_2_6",
            "Fig. 2.6: horizontal force F_hor = F_ver/4 (eq. 2.9)",
            "drum speed [rpm]",
            "F_hor [N]",
            [(rpm, d["fhor_c515"], "c = 515 N s/m"), (rpm, d["fhor_c1000"], "c = 1000 N s/m")],
        ),
        _plot(
            out,
            "fig_2_10",
            "Fig. 2.10: amplitude (eq. 2.5), c = 515 N s/m",
            "drum speed [rpm]",
            "X [m]",
            [(rpm, d[f"x_k{k}"], f"k = {k} N/m") for k in (8000, 16000, 32000)],
        ),
        _plot(
            out,
            "fig_2_11",
            "Fig. 2.11: F_rsf (eq. 2.14), c = 515 N s/m",
            "drum speed [rpm]",
            "F_rsf [N]",
            [(rpm, d[f"frsf_k{k}"], f"k = {k} N/m") for k in (8000, 16000, 32000)],
            hline=0.0,
        ),
        _plot(
            out,
            "fig_2_12",
            "Fig. 2.12: amplitude (eq. 2.5), k = 16000 N/m",
            "drum speed [rpm]",
            "X [m]",
            [(rpm, d[f"x_c{c}"], f"c = {c} N s/m") for c in (515, 750, 1000)],
        ),
        _plot(
            out,
            "fig_2_13",
            "Fig. 2.13: F_rsf (eq. 2.14), k = 16000 N/m",
            "drum speed [rpm]",
            "F_rsf [N]",
            [(rpm, d[f"frsf_c{c}"], f"c = {c} N s/m") for c in (515, 750, 1000)],
            hline=0.0,
        ),
        _plot(
            out,
            "fig_3_1",
            "Fig. 3.1: dynamic factor H(r) (eq. 3.5)",
            "r = w / w_n",
            "H",
            [(d["r"], d[f"h_z{z}"], f"zeta = {z}") for z in ("0.1", "0.261", "0.5", "1")],
        ),
    ]
    made.append(_optimum_figure(d, out / "fig_2_14.png"))
    for speed, fig in (("180", "5_1"), ("600", "5_2")):
        made.append(
            _plot(
                out,
                f"fig_{fig}",
                f"Fig. {fig.replace('_', '.')}: SDOF response at {speed} rpm",
                "time [s]",
                "x [m] / F_rsf x 1e-4 [N]",
                [
                    (d[f"t_{speed}"], d[f"xt_{speed}"], "x(t)"),
                    (d[f"t_{speed}"], d[f"frsft_{speed}"] * 1e-4, "F_rsf(t) x 1e-4"),
                ],
            )
        )
    return made


def _optimum_figure(d: np.lib.npyio.NpzFile, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True, constrained_layout=True)
    for ax, key, label in zip(
        axes,
        ("c_opt", "x_opt", "frsf_opt"),
        ("optimum c [N s/m]", "X [m] (eq. 2.5)", "F_rsf [N] (eq. 2.14)"),
        strict=True,
    ):
        ax.plot(d["rpm"], d[key])
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[2].axhline(50.0, color="k", lw=0.8)
    axes[2].set_xlabel("drum speed [rpm]")
    axes[0].set_title("Fig. 2.14: c minimising X subject to F_rsf >= 50 N")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_figures(run_dir: Path, out: Path) -> list[Path]:
    """3D counterparts from a saved run: F_rsf against speed, SDOF (eq. 2.14 and the
    dynamic criterion) beside the margin measured at the feet; tub displacement and cabinet
    walk over the program.
    A run whose summary status is not "ok" (diverged, interrupted) is refused (InputError)."""
    import json

    from washsim3d.errors import InputError
    from washsim3d.trajectory import Trajectory

    summary = json.loads((run_dir / "summary.json").read_text())
    status = summary.get("status", "ok")
    if status != "ok":  # a diverged or interrupted run has no result to draw
        raise InputError(
            "status",
            status,
            f'a finished run (summary status "ok"), not this {status} one: redo it with washsim3d run',
            where=str(run_dir),
        )
    rows = summary["f_rsf_by_speed"]
    speeds = [r["speed_rpm"] for r in rows]
    made = [
        _plot(
            out,
            "run_f_rsf_vs_speed",
            f"{summary['scenario']}: resistive sliding force",
            "drum speed [rpm]",
            "F_rsf [N]",
            [
                (speeds, [r["sdof_f_rsf_n"] for r in rows], "SDOF twin (eq. 2.14, static weight)"),
                (
                    speeds,
                    [r.get("sdof_f_rsf_dynamic_n", np.nan) for r in rows],
                    "SDOF twin, dynamic (normal force modulated)",
                ),
                (speeds, [r["measured_min_f_rsf_n"] for r in rows], "3D, measured at the feet (minimum)"),
            ],
            hline=0.0,
        )
    ]
    trajectory_path = run_dir / "trajectory.npz"
    if trajectory_path.exists():
        made.append(run_walk_figure(Trajectory.load(trajectory_path), summary, out / "run_walk.png"))
    return made


def run_walk_figure(t: Any, summary: dict[str, Any], path: Path) -> Path:
    """A run over its program, on three axes that share time: the cabinet's walk (mm, with
    its yaw, mrad, on a twin axis), the tub's displacement (mm: its own scale, tens of mm
    against the walk's hundreds), and the drum's and the program's speed (rpm); each program
    segment marked and numbered as the summary's table numbers it."""
    import matplotlib.pyplot as plt

    from washsim3d.analysis import signals

    time = t["time"]
    fig, (walk_ax, tub_ax, speed_ax) = plt.subplots(
        3, 1, figsize=(10, 7.5), sharex=True, height_ratios=(1.2, 1.0, 0.8)
    )
    walk_ax.plot(time, signals.walk_series(t) * 1e3, color="C5", label="walk (net distance)")
    walk_ax.set_ylabel("walk [mm]")
    yaw_ax = walk_ax.twinx()
    yaw_ax.plot(time, np.unwrap(t["cabinet_yaw_rad"]) * 1e3, color="C6", lw=0.8, label="yaw")
    yaw_ax.set_ylabel("yaw [mrad]")
    lines = walk_ax.get_lines() + yaw_ax.get_lines()
    walk_ax.legend(lines, [line.get_label() for line in lines], loc="upper left")
    for k, name in ((2, "z (vertical)"), (1, "y (lateral)")):
        tub_ax.plot(time, t["tub_displacement_m"][:, k] * 1e3, lw=0.5, label=f"tub {name}")
    tub_ax.set_ylabel("tub displacement [mm]")
    tub_ax.legend(loc="upper left")
    speed_ax.plot(time, np.abs(t["drum_speed_rpm"]), lw=0.8, label="drum (measured)")
    if "reference_rpm" in t.signals:
        speed_ax.plot(time, np.abs(t["reference_rpm"]), lw=1.0, ls="--", color="C1", label="program")
    speed_ax.set_ylabel("speed [rpm]")
    speed_ax.set_xlabel("time [s]")
    speed_ax.legend(loc="upper left")
    for seg in summary.get("walk_by_segment") or []:
        for ax in (walk_ax, tub_ax, speed_ax):
            ax.axvline(seg["start_s"], color="0.6", lw=0.6, ls=":")
        walk_ax.text(
            0.5 * (seg["start_s"] + seg["end_s"]),
            1.01,
            f"{seg['segment']} {seg['kind']}",
            transform=walk_ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=7,
            rotation=90,
        )
    for ax in (walk_ax, tub_ax, speed_ax):
        ax.grid(True, alpha=0.3)
    walk_ax.set_title(f"{summary['scenario']}: walk, tub and drum over the program", pad=48)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def validation_figure(validation_json: Path, out: Path) -> Path:
    """3D counterpart of Figs. 2.10/2.12: the vertical tub amplitude against speed, eq. 2.5
    beside each constraint configuration of the same MJCF machine (``validate-sdof --json``)."""
    import json

    rows = json.loads(validation_json.read_text())
    configurations = list(dict.fromkeys(r["configuration"] for r in rows))
    first = [r for r in rows if r["configuration"] == configurations[0]]
    curves = [([r["speed_rpm"] for r in first], [r["sdof_amplitude_m"] for r in first], "SDOF, eq. 2.5")]
    for name in configurations:
        mine = [r for r in rows if r["configuration"] == name]
        curves.append(([r["speed_rpm"] for r in mine], [r["mjcf_amplitude_m"] for r in mine], f"3D: {name}"))
    return _plot(
        out,
        "fig_3d_amplitude_vs_speed",
        "Tub amplitude: SDOF vs the 3D machine released step by step",
        "drum speed [rpm]",
        "X [m]",
        curves,
    )


def all_figures(
    out: Path, *, mr_loops: Path, validation: Path, run_dir: Path
) -> tuple[list[Path], list[str]]:
    """``washsim3d figures``: the thesis figures from the SDOF curves, and those of the saved
    files that exist (MR loops, a validate-sdof table, a run directory); (figures, notes on
    what was missing). InputError names the option whose file is not what it should be."""
    for flag, path in (("--mr-loops", mr_loops), ("--validation", validation)):
        if path.exists() and not path.is_file():
            raise InputError(flag, str(path), "a file (this path is a directory)")
    if run_dir.exists() and not run_dir.is_dir():
        raise InputError("--run", str(run_dir), "a run directory (this path is a file)")
    out.mkdir(parents=True, exist_ok=True)
    data = sdof_figure_data(out / "sdof_curves.npz")
    made = thesis_figures(data, out)
    if mr_loops.exists():
        try:
            mr_loops_figure(mr_loops, out / "fig_4_7.png")
        except (ValueError, EOFError, KeyError, OSError, zipfile.BadZipFile) as err:
            raise InputError(
                "--mr-loops", str(mr_loops), f"the mr_loops.npz of washsim3d mr-loop ({err})"
            ) from None
        made.append(out / "fig_4_7.png")
    notes = []
    if not mr_loops.exists():
        notes.append(f"Fig. 4.7: no {mr_loops} (run washsim3d mr-loop first)")
    if validation.exists():
        try:
            made.append(validation_figure(validation, out))
        except (ValueError, KeyError, TypeError, UnicodeDecodeError) as err:
            raise InputError(
                "--validation", str(validation), f"the output of washsim3d validate-sdof --json ({err})"
            ) from None
    else:
        notes.append(f"3D amplitude figure: no {validation} (washsim3d validate-sdof --json > {validation})")
    if (run_dir / "summary.json").exists():
        made += run_figures(run_dir, out)
    else:
        notes.append(
            f"3D run figures: no {run_dir}/summary.json (run washsim3d run experiments/walk_nominal.toml)"
        )
    return made, notes
