"""The spin supervisor's gains: unbalance from the plateau's speed ripple, then a spin cap.

What production washers do (thesis section 3.4: "the controlling unit determines the spin
profile to be followed"): on the distribution plateau (the thesis: 100 rpm; here 80 rpm by
default, off the 3D machine's rocking modes) the drum runs under PI control; the
unbalance's gravity torque m g r cos(w t) (eq. 3.12) ripples its speed, and the ripple's
deviation about the reference (eq. 3.13) is read as an unbalance through a
calibration table; a second table turns that estimate into the fastest spin allowed.

:class:`SpinSupervisor` is a controller kind (washsim3d.control.registry): its damper law
is passive (compiled, so the native element step keeps its speed), and the program
supervision itself, Python called at the sample times, lives in washsim3d.sim.supervisor.

The default tables are measured on the nominal machine (``thesis_2002_friction``, 4.5 kg
balanced, unbalance at 0.2 m, mu = 0.3; docs/topics/supervisor.md):

- calibration ``calibration_std_rpm`` -> ``calibration_unbalance_kg_m``: the ripple that the
  supervisor's own measurement (``settle_s`` after the plateau starts, ``measure_s`` long)
  reads on that machine at each unbalance (washsim3d.studies.ripple.calibrate);
- caps ``unbalance_kg_m`` -> ``spin_rpm``: from runs of the nominal machine under this
  supervisor (see :data:`CAP_SPIN_RPM`). Not from the SDOF dynamic sliding criterion
  (washsim3d.sdof.dynamic_sliding_margin): the friction twin of this machine never slides at
  any spin up to 1600 rpm for m_u <= 0.7 kg m at mu = 0.3 (margin >= 77 N), so it would
  cap nothing, while the 3D machine walks 38 mm at 1000-1400 rpm from 0.25 kg m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from washsim3d.control.controllers import LAW_PASSIVE, Command, Controller, Measurements
from washsim3d.errors import InputError
from washsim3d.machine.drive import MAX_SPEED_RPM
from washsim3d.quantities import quantity

DISTRIBUTION_RPM = 80.0
"""rpm: the speed the default calibration was measured at."""
SETTLE_S = 1.5
"""s: from the plateau's start to the first sample (the PI loop's slowest pole, about
-4.2 1/s on this machine, leaves 0.2 % of the start transient)."""
MEASURE_S = 2.25
"""s: three whole revolutions at 80 rpm, so the deviation of a 1x ripple does not depend on
its phase; every second more on the plateau walks (0.7 kg m: 10.2 mm after 3 + 5 s, 5.7 mm
after 1.5 + 2.5 s)."""
LAUNDRY_STICKS_RPM = 70.0
"""rpm: the laundry sticks to the drum wall above this speed (thesis section 3.2, eq. 3.11)."""
# measured on thesis_2002_friction (docs/topics/supervisor.md; washsim3d.studies.ripple.calibrate)
CALIBRATION_UNBALANCE_KG_M = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)
CALIBRATION_STD_RPM = (0.001, 1.838, 3.649, 5.150, 6.669, 8.124, 9.544, 10.898)
CAP_UNBALANCE_KG_M = (0.2, 0.22)
CAP_SPIN_RPM = (1400.0, 0.0)
"""Measured on the nominal machine with this supervisor's defaults (80 rpm plateau, 300 rpm/s
ramps, braked run-down) over experiments/programs/supervisor_short.toml, mu = 0.3
(docs/topics/supervisor.md), walk over the run. Middle unbalance: at 1400 rpm 0.05 mm at 0.2 kg m but
38 mm at 0.25 (the spin walks); at 1000 rpm 1.2, 2.7, 2.4, 14.9 mm at 0.3, 0.4, 0.5, 0.6.
Front or rear (the ripple cannot tell): 1.9 mm at 0.15 (front, 1400 rpm), 3.2 mm at 0.2 (rear,
1400 and 1000 rpm), but 38 mm at 0.25 (rear, 1000 rpm) and 6.3-9.8 mm at 0.3 (front, rear,
1000 rpm; 8.9 at 600 rpm), on the ramp through resonance. So: 1400 rpm up to 0.2 kg m and
the spin refused (braked from the plateau: 0.5 mm at 0.4, 5.3 mm at 0.7) from 0.22; nothing
between 0.2 and 0.25 kg m and nothing above 1400 rpm was measured."""


MAX_ATTEMPTS = 10
"""The most redistribution attempts a supervisor may make."""
REDISTRIBUTE_RPM = 52.0
"""rpm: the drum speed the laundry is tumbled at to redistribute it (the default program's
wash tumble, below the 70 rpm at which it sticks)."""
REDISTRIBUTE_S = 5.0
"""s: how long it tumbles there before the distribution ramp."""
DISTRIBUTION_RAMP_RPM_PER_S = 5.0
"""rpm/s: the distribution ramp from the tumble back to the distribution speed (52 -> 80 rpm
in 5.6 s): slowly through the speed at which the laundry sticks, so where it sticks is
spread."""
_OURS_REDISTRIBUTE = "washsim3d's choice (not measured on a machine)"


def _rpm(default: float, source: str) -> float:
    return quantity(default, unit="rpm", source=source, gt=0.0, le=MAX_SPEED_RPM)


def _table(default: tuple[float, ...], unit: str, source: str, **bounds: float) -> list[float]:
    """A column of a supervisor's table: a list of values >= 0 (``bounds``: an upper one too)."""
    return quantity(
        unit=unit,
        source=f"{source}, measured on thesis_2002_friction (docs/topics/supervisor.md)",
        ge=0.0,
        items=True,
        default_factory=lambda: list(default),
        **bounds,
    )


def _increasing(name: str, values: np.ndarray, *, strict: bool = True) -> None:
    steps = np.diff(values)
    if values.size < 2 or np.any(steps <= 0 if strict else steps < 0) or not np.all(np.isfinite(values)):
        raise InputError(f"spin_supervisor.{name}", values.tolist(), "at least two finite, increasing values")


@dataclass
class SpinSupervisor(Controller):
    """Estimate the unbalance on the plateau and cap the spin (see the module docstring).

    ``plateau_rpm``: the program's distribution plateau (a ``hold`` at this speed followed
    by a faster segment), which the supervisor runs at ``distribution_rpm`` instead (and
    the ramp into it), measuring there: the calibration must be at that speed (the defaults
    are at 80 rpm, off the nominal machine's rocking modes at 92-94 rpm, and above the 67 rpm
    at which the laundry sticks, thesis eq. 3.11); ``settle_s``: from the hold's start to
    the first speed sample; ``measure_s``: the sampling window (the thesis: 20 s of 77 ms
    samples); ``cut_plateau``: 1 leaves the plateau as soon as the estimate is made, 0 keeps
    its full length; ``ramp_rpm_per_s``: the ramps after the plateau are made at least this
    steep (through the resonance quickly; 0: as the program has them). Time saved by the
    cut and the ramps goes to the final segment where it is a coast or a spin (the rest of
    the program moves earlier; a run that ends on the spin keeps spinning to its end). A
    cap at or below ``distribution_rpm`` refuses the spin: the drum stops from the plateau
    (braked, with ``brake``).
    ``brake``: 1 turns a final coast after the spin (or, refused, the plateau's end) into a
    ramp to rest at
    ``ramp_rpm_per_s`` (the drive brakes: a coast from the spin passes the resonance slowly
    and walks; the program ends early, the motor off after it), 0 keeps it.
    ``redistribute_attempts``: while an estimate caps the spin below the program's top speed,
    up to this many times the drum drops to ``redistribute_rpm`` (below the sticking speed:
    the laundry falls and tumbles) for ``redistribute_s``, climbs back to
    ``distribution_rpm`` at ``distribution_ramp_rpm_per_s`` (where it sticks again, spread
    anew) and estimates again on a new plateau; the program after it moves later (the run
    grows by the attempts' time). Then it spins at the speed the last estimate allows.
    Units: rpm, s, kg m.
    """

    plateau_rpm: float = _rpm(100.0, "the program's distribution plateau")
    distribution_rpm: float = _rpm(DISTRIBUTION_RPM, "the speed the supervisor measures at")
    ramp_rpm_per_s: float = quantity(300.0, unit="rpm/s", source="docs/topics/supervisor.md", ge=0.0)
    settle_s: float = quantity(SETTLE_S, unit="s", source="the PI loop's slowest pole (SETTLE_S)", ge=0.0)
    measure_s: float = quantity(MEASURE_S, unit="s", source="three revolutions at 80 rpm (MEASURE_S)", gt=0.0)
    cut_plateau: float = quantity(1.0, unit="1", source="0 keeps the plateau, 1 cuts it", ge=0.0, le=1.0)
    brake: float = quantity(1.0, unit="1", source="0 coasts, 1 brakes to rest", ge=0.0, le=1.0)
    redistribute_attempts: float = quantity(
        0.0,
        unit="1",
        source="0: cap or refuse only; a production washer tries to redistribute a few times (issue 24)",
        ge=0.0,
        le=MAX_ATTEMPTS,
    )
    redistribute_rpm: float = quantity(
        REDISTRIBUTE_RPM,
        unit="rpm",
        source="below the 70 rpm at which the laundry sticks (thesis section 3.2): the wash tumble's 52 rpm",
        gt=0.0,
        le=MAX_SPEED_RPM,
    )
    redistribute_s: float = quantity(
        REDISTRIBUTE_S, unit="s", source=_OURS_REDISTRIBUTE + " (about 4 revolutions at 52 rpm)", gt=0.0
    )
    distribution_ramp_rpm_per_s: float = quantity(
        DISTRIBUTION_RAMP_RPM_PER_S,
        unit="rpm/s",
        source=_OURS_REDISTRIBUTE + " (slowly through the sticking speed, as a distribution ramp is)",
        gt=0.0,
    )
    calibration_std_rpm: list[float] = _table(CALIBRATION_STD_RPM, "rpm", "the measured ripple")
    calibration_unbalance_kg_m: list[float] = _table(CALIBRATION_UNBALANCE_KG_M, "kg m", "the calibration")
    unbalance_kg_m: list[float] = _table(CAP_UNBALANCE_KG_M, "kg m", "the caps' knots (CAP_SPIN_RPM)")
    spin_rpm: list[float] = _table(CAP_SPIN_RPM, "rpm", "the caps (CAP_SPIN_RPM)", le=MAX_SPEED_RPM)
    name: str = "spin_supervisor"

    def __post_init__(self) -> None:
        super().__post_init__()  # each gain in its range (the fields' quantity())
        if not (LAUNDRY_STICKS_RPM <= self.distribution_rpm <= self.plateau_rpm):
            raise InputError(
                "spin_supervisor.distribution_rpm",
                self.distribution_rpm,
                f"a speed from {LAUNDRY_STICKS_RPM:g} rpm (the laundry sticks, thesis eq. 3.11) "
                f"to plateau_rpm = {self.plateau_rpm:g} rpm",
            )
        default = list(self.calibration_std_rpm) == list(CALIBRATION_STD_RPM)
        if default and self.distribution_rpm != DISTRIBUTION_RPM:
            raise InputError(
                "spin_supervisor.calibration_std_rpm",
                "(the default)",
                f"a calibration at distribution_rpm = {self.distribution_rpm:g} rpm "
                f"(the default table is measured at {DISTRIBUTION_RPM:g} rpm)",
            )
        if self.cut_plateau not in (0, 1):
            raise InputError(
                "spin_supervisor.cut_plateau", self.cut_plateau, "0 (keep the plateau) or 1 (cut it)"
            )
        if self.brake not in (0, 1):
            raise InputError("spin_supervisor.brake", self.brake, "0 (coast) or 1 (brake to rest)")
        if self.redistribute_attempts != int(self.redistribute_attempts):
            raise InputError(
                "spin_supervisor.redistribute_attempts",
                self.redistribute_attempts,
                f"a whole number of attempts from 0 to {MAX_ATTEMPTS}",
            )
        if not self.redistribute_rpm < LAUNDRY_STICKS_RPM:
            raise InputError(
                "spin_supervisor.redistribute_rpm",
                self.redistribute_rpm,
                f"a speed below {LAUNDRY_STICKS_RPM:g} rpm (the laundry must fall from the wall to be "
                "redistributed)",
            )
        std, mu = (
            np.asarray(self.calibration_std_rpm, float),
            np.asarray(self.calibration_unbalance_kg_m, float),
        )
        if std.shape != mu.shape:
            raise InputError(
                "spin_supervisor.calibration_unbalance_kg_m",
                mu.tolist(),
                f"{std.size} values, one per calibration_std_rpm",
            )
        _increasing("calibration_std_rpm", std)
        _increasing("calibration_unbalance_kg_m", mu)
        knots, caps = np.asarray(self.unbalance_kg_m, float), np.asarray(self.spin_rpm, float)
        if knots.shape != caps.shape:
            raise InputError(
                "spin_supervisor.spin_rpm", caps.tolist(), f"{knots.size} speeds, one per unbalance_kg_m"
            )
        _increasing("unbalance_kg_m", knots)
        if np.any(np.diff(caps) > 0) or np.any(caps < 0):
            raise InputError(
                "spin_supervisor.spin_rpm", caps.tolist(), "speeds >= 0 that never rise with the unbalance"
            )

    # the damper law: passive (compiled; the supervision works on the program, at samples)
    def __call__(self, m: Measurements) -> Command:
        return Command()

    def kernel(self) -> tuple[int, np.ndarray]:
        return LAW_PASSIVE, np.zeros(0)

    def estimate(self, std_rpm: float) -> float:
        """The unbalance (kg m) the calibration reads from a ripple deviation (rpm): linear
        between the knots, continued with the last interval's slope above the table (a
        larger ripple than calibrated must not read as the table's largest unbalance), and
        never below 0."""
        std, mu = (
            np.asarray(self.calibration_std_rpm, float),
            np.asarray(self.calibration_unbalance_kg_m, float),
        )
        if std_rpm > std[-1]:
            slope = (mu[-1] - mu[-2]) / (std[-1] - std[-2])
            return float(mu[-1] + slope * (std_rpm - std[-1]))
        return max(0.0, float(np.interp(std_rpm, std, mu)))

    def cap_rpm(self, unbalance_kg_m: float) -> float:
        """The fastest spin allowed for an estimated unbalance (kg m), rpm: linear between
        the knots, the end values outside."""
        return float(np.interp(unbalance_kg_m, self.unbalance_kg_m, self.spin_rpm))
