"""The SDOF approximation, validated on the same MJCF machine.

The 3D washer is constrained towards the thesis's one degree of freedom (cabinet fixed,
tub on its vertical slide only) and must match eq. 2.5; then the constraints are released
one by one and the difference from the SDOF is reported, not hidden.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from washsim3d import sdof
from washsim3d.errors import InputError
from washsim3d.machine.model import Constraints
from washsim3d.machine.params import MachineParams
from washsim3d.studies.steady import run_constant_speed

DEFAULT_SPEEDS_RPM = (60.0, 100.0, 140.0, 155.0, 166.0, 180.0, 250.0, 400.0, 600.0, 1000.0, 1400.0)

# the SDOF has no housing: the ladder compares the suspension alone (the bumpers would
# clip the 22.8 mm resonance at the top pads' 15 mm free clearance)
LADDER: tuple[tuple[str, Constraints], ...] = (
    ("vertical", Constraints(cabinet_fixed=True, tub_dofs=("z",), contacts=False)),
    ("vertical+rotation", Constraints(cabinet_fixed=True, tub_dofs=("z", "rot"), contacts=False)),
    ("tub_6dof", Constraints(cabinet_fixed=True, contacts=False)),
    ("free_cabinet", Constraints(contacts=False)),
)
"""Constraint configurations, from the thesis's SDOF towards the full machine."""


@dataclass(frozen=True)
class Comparison:
    """One speed of one configuration: the vertical tub amplitude, SDOF vs MJCF."""

    configuration: str
    speed_rpm: float
    sdof_amplitude_m: float
    mjcf_amplitude_m: float

    @property
    def rel_error(self) -> float:
        return self.mjcf_amplitude_m / self.sdof_amplitude_m - 1.0

    def as_dict(self) -> dict[str, float | str]:
        return {
            "configuration": self.configuration,
            "speed_rpm": self.speed_rpm,
            "sdof_amplitude_m": self.sdof_amplitude_m,
            "mjcf_amplitude_m": self.mjcf_amplitude_m,
            "rel_error": self.rel_error,
        }


def run_ladder(
    params: MachineParams,
    *,
    speeds_rpm: tuple[float, ...] = DEFAULT_SPEEDS_RPM,
    configurations: tuple[str, ...] = tuple(name for name, _ in LADDER),
    settle_s: float = 4.0,
) -> list[Comparison]:
    """Vertical tub amplitude of each configuration at each speed against eq. 2.5.

    The SDOF parameters are the reduction of the parameter set (``params.to_sdof()``), so
    the comparison tests the 3D machine against the thesis model it reduces to.
    """
    known = dict(LADDER)
    sdof_params = params.to_sdof()
    rows = []
    for name in configurations:
        for rpm in speeds_rpm:
            # the suspension against eq. 2.5: the SDOF has no cabinet walls, and near the
            # rigid-body resonances the released tub swings past where they would be
            steady = run_constant_speed(
                params, rpm, constraints=known[name], settle_s=settle_s, check_walls=False
            )
            rows.append(
                Comparison(
                    configuration=name,
                    speed_rpm=rpm,
                    sdof_amplitude_m=float(sdof.amplitude(rpm * sdof.RPM, sdof_params)),
                    mjcf_amplitude_m=float(steady.tub_amplitude[2]),
                )
            )
    return rows


def worst_error(rows: list[Comparison], configuration: str) -> float:
    return float(np.max([abs(r.rel_error) for r in rows if r.configuration == configuration]))


def configurations(text: str | None) -> tuple[str, ...]:
    """The ``--configurations`` list (comma-separated LADDER names; None: all of them)."""
    known = [name for name, _ in LADDER]
    names = text.split(",") if text is not None else known
    for name in names:
        if name not in known:
            raise InputError("--configurations", name, "comma-separated names from " + ", ".join(known))
    return tuple(names)


def table(rows: list[Comparison]) -> list[str]:
    """The lines ``washsim3d validate-sdof`` prints (mm, %)."""
    lines = [f"{'configuration':<18} {'rpm':>7} {'SDOF X [mm]':>12} {'MJCF X [mm]':>12} {'error':>8}"]
    return lines + [
        f"{r.configuration:<18} {r.speed_rpm:7.1f} {r.sdof_amplitude_m * 1e3:12.3f} "
        f"{r.mjcf_amplitude_m * 1e3:12.3f} {r.rel_error * 100:7.2f}%"
        for r in rows
    ]
