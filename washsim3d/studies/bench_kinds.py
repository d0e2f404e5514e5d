"""``washsim3d bench --kinds``: the full-over-bare step ratio of every controller kind.

Each kind runs the bench scenario (experiments/bench.toml: the main job's program, two
Spencer MR dampers, the PI drive, every walk metric) with its own controller, and each
ratio is measured side by side against the bare engine replaying that very run
(:func:`washsim3d.studies.bench.step_costs`: interleaved (full, bare) pairs, median), so a
shared machine's load shifts both sides of a ratio alike. What a kind needs changes:

- active kinds cannot push through the Spencer dampers (scenario rule): they run on the
  main job's dry-friction dampers (:data:`ACTIVE_DAMPER`; not the Bingham MR model, whose
  callback writes the model's tendon friction and damping, which a replay of the logged
  controls cannot reproduce), at their control period as the physics step
  (:data:`washsim3d.control.registry.ACTIVE_DT` unless the kind says otherwise);
- ``mr_scheduled`` designs its table once, before timing.

The run is ``duration_s`` of the program (default :data:`KIND_DURATION_S`: through the
52 rpm tumble into the 100 rpm plateau, where the active laws' schedule is on).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

import mujoco

from washsim3d.control.registry import CONTROLLERS, KINDS
from washsim3d.errors import InputError
from washsim3d.inputs.scenario import Scenario, load_scenario
from washsim3d.studies.bench import BENCH_SCENARIO, TARGETS, step_costs

ACTIVE_DAMPER = "friction"
"""The damper kind the active laws run on in the bench (they refuse the Spencer model)."""
KIND_DURATION_S = 45.0
"""s of the program each kind runs: 30 s tumble, the ramp, 10 s of the 100 rpm plateau."""
QUICK_DURATION_S = 10.0
LIMIT = TARGETS["ratio_full_over_bare"][1]


def parse_kinds(text: str) -> tuple[str, ...]:
    """``all`` or a comma-separated list of kinds (InputError naming the bad one)."""
    if text.strip() == "all":
        return CONTROLLERS
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    for kind in kinds:
        if kind not in KINDS:
            raise InputError("--kinds", kind, "'all' or kinds separated by commas: " + ", ".join(CONTROLLERS))
    if not kinds:
        raise InputError("--kinds", text, "'all' or kinds separated by commas: " + ", ".join(CONTROLLERS))
    return kinds


def kind_scenario(base: Scenario, kind: str, *, duration_s: float) -> Scenario:
    """The bench scenario with ``kind``'s controller at its defaults (see the module docstring)."""
    changes: dict[str, Any] = {"controller.kind": kind, "run.duration_s": duration_s}
    info = KINDS[kind]
    if info.active:
        changes["machine.set.suspension.damper_kind"] = ACTIVE_DAMPER
        changes["physics.timestep_s"] = info.default_ctrl_dt
    return base.with_changes(changes)


def kind_costs(
    kinds: Sequence[str],
    *,
    repeats: int = 3,
    quick: bool = False,
    duration_s: float | None = None,
    say: Callable[[str], None] = lambda s: None,
) -> dict[str, Any]:
    """One row per kind: its steps, bare and full us per step, the median ratio (min, max).
    ``duration_s`` (s) replaces the run's length (KIND_DURATION_S, or QUICK_DURATION_S)."""
    base = load_scenario(BENCH_SCENARIO)
    duration = duration_s or (QUICK_DURATION_S if quick else KIND_DURATION_S)
    rows = []
    for kind in kinds:
        scenario = kind_scenario(base, kind, duration_s=duration)
        step = scenario.params.physics.timestep
        say(f"{kind}: {repeats} interleaved repeats of {duration:g} s at {step * 1e3:g} ms ...")
        out = step_costs(scenario, repeats=repeats)
        out.pop("_last")
        say(
            f"  {kind}: ratio {out['ratio_full_over_bare']:.3f} (min {out['ratio_min']:.3f}, "
            f"max {out['ratio_max']:.3f}; bare {out['bare_us_per_step']:.2f} us, "
            f"full {out['full_us_per_step']:.2f} us)"
        )
        rows.append(
            {
                "kind": kind,
                "damper": scenario.params.suspension.damper_kind,
                "timestep_s": step,
                **{k: out[k] for k in ("steps", "bare_us_per_step", "full_us_per_step")},
                **{k: out[k] for k in ("ratio_full_over_bare", "ratio_min", "ratio_max")},
                "target_met": out["ratio_full_over_bare"] <= LIMIT,
            }
        )
    return {
        "scenario": base.name,
        "duration_s": duration,
        "repeats": repeats,
        "quick": quick,
        "kinds": rows,
        "all_met": all(r["target_met"] for r in rows),
        "machine": f"{os.cpu_count()} cores, mujoco {mujoco.__version__}",
    }


def kinds_table(result: dict[str, Any]) -> list[str]:
    rows = [
        f"washsim3d bench --kinds: scenario {result['scenario']}, {result['duration_s']:g} s each, "
        f"{result['repeats']} interleaved repeats ({result['machine']})"
        + (" [quick]" if result["quick"] else ""),
        f"{'kind':22s} {'damper':8s} {'step ms':>7s} {'bare us':>8s} {'full us':>8s} "
        f"{'ratio':>6s} {'min':>6s} {'max':>6s}",
    ]
    for r in result["kinds"]:
        rows.append(
            f"{r['kind']:22s} {r['damper']:8s} {r['timestep_s'] * 1e3:7.3f} {r['bare_us_per_step']:8.2f} "
            f"{r['full_us_per_step']:8.2f} {r['ratio_full_over_bare']:6.3f} {r['ratio_min']:6.3f} "
            f"{r['ratio_max']:6.3f}" + ("" if r["target_met"] else "   > 1.3")
        )
    missed = [r["kind"] for r in result["kinds"] if not r["target_met"]]
    rows.append(
        f"target ratio <= {LIMIT:g}: "
        + ("met by every kind" if not missed else "missed by " + ", ".join(missed))
    )
    return rows
