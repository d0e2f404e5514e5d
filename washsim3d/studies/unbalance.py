"""Unbalance estimation (thesis chapter 3).

At 100 rpm under PI control the unbalance's gravity torque m g r cos(w t) (eq. 3.12)
ripples the drum speed; the standard deviation of the encoder speed about the reference
(eq. 3.13), sampled every 77 ms for 20 s, grows with the unbalance and falls with the
balanced load (Fig. 3.9). A look-up table of that deviation over (balanced load,
unbalance), simulated on the 3D machine, is inverted to estimate the unbalance. At high
speed the tub amplitude gives it directly: m_u = M X (eqs. 3.5-3.6).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from washsim3d.errors import InputError
from washsim3d.files import write_text
from washsim3d.inputs.programs import Program, Segment
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import override
from washsim3d.studies.rundir import check_directory

REFERENCE_RPM = 100.0
SAMPLE_DT = 0.077
"""s: the thesis's encoder sampling time (section 3.3)."""
SAMPLE_S = 20.0
SETTLE_S = 6.0
THESIS_800G_STD_RPM = 10.37
"""rpm: measured for an 800 g unbalance (thesis Fig. 3.4)."""

BALANCED_GRID_KG = (0.0, 3.0, 6.0, 9.0)
UNBALANCE_GRID_KG = tuple(round(0.1 * i, 1) for i in range(17))


def ripple_std(params: MachineParams, *, balanced_kg: float, unbalance_kg: float) -> float:
    """Standard deviation of the drum speed about 100 rpm (eq. 3.13), rpm.

    The machine (with this balanced load and an unbalance mass at the parameter set's
    radius) ramps to 100 rpm under PI control, settles for SETTLE_S, and the encoder is
    sampled every 77 ms for 20 s.
    """
    from washsim3d.sim.simulation import Simulation

    machine = override(params, {"load.balanced_mass": balanced_kg, "load.unbalance_mass": unbalance_kg})
    program = Program(
        name="unbalance_estimation",
        segments=(
            Segment(kind="ramp", to_rpm=REFERENCE_RPM, duration_s=2.0),
            Segment(kind="hold", speed_rpm=REFERENCE_RPM, duration_s=SETTLE_S - 2.0 + SAMPLE_S),
        ),
    )
    trajectory = Simulation(machine, program=program, sample_dt=SAMPLE_DT).run()
    samples = trajectory["drum_speed_rpm"][trajectory["time"] > SETTLE_S + 1e-9]
    return float(np.sqrt(np.mean((np.abs(samples) - REFERENCE_RPM) ** 2)))


@dataclass(frozen=True)
class LookupTable:
    """std (rpm) over balanced load (kg) x unbalance (kg)."""

    balanced_kg: tuple[float, ...]
    unbalance_kg: tuple[float, ...]
    std_rpm: np.ndarray  # shape (len(balanced_kg), len(unbalance_kg))

    def estimate(self, std_rpm: float, balanced_kg: float) -> float:
        """Invert the table: the unbalance (kg) whose std at this balanced load matches.

        Linear interpolation between balanced-load columns, then along the (monotonic)
        std-vs-unbalance curve; outside the table the end values are returned.
        """
        loads = np.array(self.balanced_kg)
        if not loads.min() <= balanced_kg <= loads.max():
            raise InputError(
                "--balanced-kg", balanced_kg, f"a load from {loads.min():g} to {loads.max():g} kg"
            )
        curve = np.array(
            [np.interp(balanced_kg, loads, self.std_rpm[:, j]) for j in range(len(self.unbalance_kg))]
        )
        order = np.argsort(curve)
        return float(np.interp(std_rpm, curve[order], np.array(self.unbalance_kg)[order]))

    def to_json(self) -> dict:
        return {
            "balanced_kg": list(self.balanced_kg),
            "unbalance_kg": list(self.unbalance_kg),
            "std_rpm": self.std_rpm.tolist(),
        }

    @classmethod
    def from_json(cls, data: dict) -> LookupTable:
        return cls(tuple(data["balanced_kg"]), tuple(data["unbalance_kg"]), np.array(data["std_rpm"]))


def _cell(args: tuple[MachineParams, float, float]) -> float:
    params, balanced, unbalance = args
    return ripple_std(params, balanced_kg=balanced, unbalance_kg=unbalance)


def build_table(
    params: MachineParams,
    *,
    balanced_kg: Sequence[float] = BALANCED_GRID_KG,
    unbalance_kg: Sequence[float] = UNBALANCE_GRID_KG,
    workers: int = 1,
) -> LookupTable:
    """Simulate every (balanced, unbalance) cell; ``workers`` processes (callbacks are
    process-global, so parallel cells need processes, not threads)."""
    cells = [(params, b, u) for b in balanced_kg for u in unbalance_kg]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            values = list(pool.map(_cell, cells))
    else:
        values = [_cell(c) for c in cells]
    grid = np.array(values).reshape(len(balanced_kg), len(unbalance_kg))
    return LookupTable(tuple(balanced_kg), tuple(unbalance_kg), grid)


def _cached(path: Path) -> dict | None:
    """The table file's contents (None: no file); a file that is not a table is refused
    (it is not ours to overwrite)."""
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
    except (ValueError, OSError) as err:  # not JSON (or not text): not ours to overwrite
        raise InputError("--table", str(path), f"a look-up table file of washsim3d ({err})") from None
    if not isinstance(data, dict) or not {"key", "table"} <= set(data):
        raise InputError("--table", str(path), "a look-up table file of washsim3d (keys 'key' and 'table')")
    return data


def cached_table(params: MachineParams, path: Path, **kwargs) -> LookupTable:  # noqa: ANN003
    """The table from ``path`` if it was built for these parameters, else built and saved."""
    key = _params_key(params, kwargs)
    data = _cached(path)
    if data is not None and data.get("key") == key:
        return LookupTable.from_json(data["table"])
    table = build_table(params, **kwargs)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps({"key": key, "table": table.to_json()}))  # atomic: never half a table
    return table


def _params_key(params: MachineParams, kwargs: dict) -> str:
    from washsim3d.quantities import to_dict

    grid = {k: list(v) for k, v in kwargs.items() if k != "workers"}
    return json.dumps({"params": to_dict(params), "grid": grid}, sort_keys=True, default=str)


def high_speed_estimate(tub_amplitude_m: float, suspended_mass: float) -> float:
    """m_u = M X (eq. 3.5 with H = 1, the corrected eq. 3.6), kg m."""
    return suspended_mass * tub_amplitude_m


def check_loads(*, balanced_kg: float, unbalance_kg: float) -> None:
    """Both loads (kg) inside the look-up table's grid."""
    grid = BALANCED_GRID_KG
    if not grid[0] <= balanced_kg <= grid[-1]:
        raise InputError("--balanced-kg", balanced_kg, f"a load from {grid[0]:g} to {grid[-1]:g} kg")
    if not 0.0 <= unbalance_kg <= UNBALANCE_GRID_KG[-1]:
        raise InputError("--unbalance-kg", unbalance_kg, f"a mass from 0 to {UNBALANCE_GRID_KG[-1]:g} kg")


def estimate(
    params: MachineParams,
    *,
    balanced_kg: float,
    unbalance_kg: float,
    table_path: Path | None = None,
    workers: int = 2,
    say: Callable[[str], None] = lambda text: None,
) -> dict[str, float]:
    """``washsim3d estimate-unbalance``: the speed ripple of a machine with this balanced load
    and unbalance (kg), and the unbalance the look-up table reads from it (kg).

    Only the table's balanced-load columns that bracket ``balanced_kg`` are built (one when
    it is on the grid), cached in ``table_path`` (default
    ``runs/unbalance_table_<loads>.json``); ``say`` hears what is being built.
    """
    check_loads(balanced_kg=balanced_kg, unbalance_kg=unbalance_kg)
    grid = BALANCED_GRID_KG
    # the table columns that bracket the load (one column when it is on the grid)
    below, above = max(g for g in grid if g <= balanced_kg), min(g for g in grid if g >= balanced_kg)
    loads = tuple(sorted({below, above}))
    path = table_path or Path("runs") / f"unbalance_table_{'_'.join(f'{g:g}' for g in loads)}.json"
    if path.is_dir():
        raise InputError("--table", str(path), "a file path (this is a directory)")
    check_directory(path.parent, field="--table")
    _cached(path)  # a file that is not a table: refused before anything is built
    say(f"look-up table: {len(loads) * len(UNBALANCE_GRID_KG)} runs of 26 s at 100 rpm (cached in {path})")
    lookup = cached_table(params, path, balanced_kg=loads, unbalance_kg=UNBALANCE_GRID_KG, workers=workers)
    std = ripple_std(params, balanced_kg=balanced_kg, unbalance_kg=unbalance_kg)
    return {
        "std_rpm": std,
        "estimated_unbalance_kg": lookup.estimate(std, balanced_kg),
        "true_unbalance_kg": unbalance_kg,
        "balanced_kg": balanced_kg,
        "thesis_measured_std_rpm_at_800g": THESIS_800G_STD_RPM,
    }


def table(result: dict[str, float]) -> list[str]:
    """The lines ``washsim3d estimate-unbalance`` prints for :func:`estimate` (rpm, g, kg)."""
    return [
        f"speed-ripple std at 100 rpm (eq. 3.13): {result['std_rpm']:.3f} rpm "
        f"(thesis, measured at 800 g: {result['thesis_measured_std_rpm_at_800g']} rpm)",
        f"estimated unbalance: {result['estimated_unbalance_kg'] * 1e3:.0f} g "
        f"(true {result['true_unbalance_kg'] * 1e3:.0f} g, balanced load {result['balanced_kg']:g} kg)",
    ]
