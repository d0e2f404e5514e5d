"""Convergence of the physics step: a scenario at each step against the same run at a
step ``refinement`` times finer (``washsim3d step-study``).

Measured per run: the tub's steady amplitude at the fastest hold (vertical harmonic at
the drum speed over its last seconds), the peak tub amplitude over the program (the
resonance passage), the distance the cabinet slid (walk path) and its net displacement
(walk). The default step is the coarsest whose ``CRITERION`` errors are all below
``TOLERANCE``; speed bought with a sloppy step does not count.

The net walk is reported, not part of the criterion: it is the small remainder of
back-and-forth sliding (55 of 266 mm of path on experiments/step_study.toml), so it
carries the path's error amplified about five-fold, and MuJoCo's soft-contact sliding
converges at first order in the step (measured: 79.0, 58.2, 56.0, 54.9, 54.3 mm at 0.5,
0.25, 0.125, 0.0625, 0.031 ms). 1 % on it would take a 0.03 ms step, 16x the cost.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from washsim3d.analysis import sections
from washsim3d.inputs.scenario import Scenario
from washsim3d.sdof import RPM, harmonic_amplitude
from washsim3d.studies import experiment

TOLERANCE = 0.01
QUANTITIES = ("spin_amplitude_m", "max_tub_amplitude_m", "walk_path_m", "walk_m")
CRITERION = ("spin_amplitude_m", "max_tub_amplitude_m", "walk_path_m")


def _measure(scenario: Scenario, timestep: float) -> dict[str, float]:
    run = scenario.with_changes({"physics.timestep_s": timestep, "run.baseline": False})
    sim, t = experiment.simulate_scenario(run)
    fastest = max(
        (i for i, s in enumerate(run.program.segments) if s.kind == "hold"),
        key=lambda i: run.program.segments[i].speed_rpm,
    )
    start = sum(s.duration_s for s in run.program.segments[:fastest])
    hold = run.program.segments[fastest]
    window = (t["time"] >= start + hold.duration_s - min(5.0, hold.duration_s / 2)) & (
        t["time"] <= start + hold.duration_s
    )
    amplitude, _ = harmonic_amplitude(
        t["time"][window], t["tub_displacement_m"][window, 2], hold.speed_rpm * RPM
    )
    walk = sections.walk_metrics(t)
    return {
        "spin_amplitude_m": float(amplitude),
        "max_tub_amplitude_m": sections.vibration_metrics(t, run.params)["max_tub_amplitude_m"],
        "walk_path_m": walk["walk_path_m"],
        "walk_m": walk["walk_m"],
    }


def step_study(
    scenario: Scenario,
    *,
    timesteps: tuple[float, ...] = (1e-3, 5e-4, 2.5e-4, 1.25e-4),
    refinement: int = 4,
    say: Callable[[str], None] = lambda s: None,
) -> dict[str, Any]:
    """Rows (step, finer step, the quantities at both, relative errors) and the chosen step."""
    cache: dict[float, dict[str, float]] = {}

    def at(dt: float) -> dict[str, float]:
        if dt not in cache:
            say(f"  {scenario.name} at {dt * 1e3:g} ms ...")
            cache[dt] = _measure(scenario, dt)
        return cache[dt]

    rows = []
    for dt in sorted(timesteps, reverse=True):
        coarse, fine = at(dt), at(dt / refinement)
        errors = {q: abs(coarse[q] - fine[q]) / max(abs(fine[q]), 1e-12) for q in QUANTITIES}
        rows.append(
            {
                "timestep_s": dt,
                "reference_timestep_s": dt / refinement,
                **{q: coarse[q] for q in QUANTITIES},
                **{f"reference_{q}": fine[q] for q in QUANTITIES},
                **{f"error_{q}": errors[q] for q in QUANTITIES},
                "converged": bool(max(errors[q] for q in CRITERION) < TOLERANCE),
            }
        )
    converged = [r["timestep_s"] for r in rows if r["converged"]]
    return {
        "scenario": scenario.name,
        "tolerance": TOLERANCE,
        "criterion": list(CRITERION),
        "refinement": refinement,
        "rows": rows,
        "coarsest_converged_timestep_s": max(converged) if converged else None,
        "default_timestep_s": scenario.params.physics.timestep,
    }


def table(result: dict[str, Any]) -> list[str]:
    lines = [
        f"step study: {result['scenario']}, each step against {result['refinement']}x finer "
        f"(error tolerance {result['tolerance']:.0%})",
        "step [ms]  spin amp [mm]  err    peak amp [mm]  err    walk path [mm] err    "
        "net walk [mm]  err (reported)  converged",
    ]
    for r in result["rows"]:
        lines.append(
            f"{r['timestep_s'] * 1e3:8.4g}  "
            + "  ".join(f"{r[q] * 1e3:9.3f} {r['error_' + q]:7.2%}" for q in QUANTITIES)
            + f"   {'yes' if r['converged'] else 'no'}"
        )
    best = result["coarsest_converged_timestep_s"]
    lines.append(
        "coarsest converged step: "
        + (f"{best * 1e3:g} ms" if best else "none")
        + f"; the scenario's step: {result['default_timestep_s'] * 1e3:g} ms"
    )
    return lines
