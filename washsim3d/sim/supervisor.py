"""Supervisors: Python called at sample times that rewrites the rest of the program.

The element step reads the drive's reference from the program table
(``reference_from_table(program, time)``, washsim3d.sim.element_step) through a pointer the
native callback holds. A :class:`Supervisor` is called by the run loop
(washsim3d.sim.simulation) after every sample block, between ``mj_step`` calls, and may
rewrite the rows of that table *in place* (same shape, same array: the pointer stays valid)
for the time still to come. So a supervisor costs one Python call per sample, never one per
physics step, and the compiled path keeps its speed.

:class:`SpinSupervision` is the ``spin_supervisor`` kind's (washsim3d.control.supervision):
the plateau moved to its distribution speed (at t = 0) -> speed samples there -> ripple
deviation (thesis eq. 3.13) -> unbalance (the calibration table) -> spin cap (the cap
table) -> while the cap is below the program's top speed and attempts are left, a
redistribution inserted (down to a tumble, a slow ramp back, a new plateau, a new
estimate) -> the program after the plateau rewritten: the plateau cut short, the ramps made
steep, the speeds capped (or the spin refused), the run-down braked. Its attempts and
decision go to ``summary.json``.

A redistribution makes the program longer: the table is built with spare rows after its
end (:func:`program_table`, zero-length coasts the reference never reaches), which an
attempt fills, and the run loop steps on by the supervisor's ``added_s``.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from washsim3d.control.controllers import Controller
from washsim3d.control.supervision import SpinSupervisor
from washsim3d.errors import InputError
from washsim3d.inputs.programs import KINDS as SEGMENT_KINDS

START, KIND, DURATION, SPEED, TO, TURN, PAUSE, SPEED0 = range(8)  # program table columns
_TUMBLE, _HOLD, _RAMP, _COAST = (float(SEGMENT_KINDS.index(k)) for k in ("tumble", "hold", "ramp", "coast"))


ATTEMPT_ROWS = 4
"""Program rows a redistribution inserts: the ramp down, the tumble, the distribution ramp,
the new plateau."""


class Supervisor(Protocol):
    """What the run loop calls: ``on_sample(time s, drum speed rpm)`` after each sample block;
    it may rewrite the rows of ``program`` (given at construction) that lie in the future.
    ``decision()``: what it decided, for the summary (None: nothing yet). ``added_s``: how
    much longer it has made the program (s); the run steps on by as much."""

    added_s: float

    def on_sample(self, time_s: float, drum_speed_rpm: float) -> None: ...

    def decision(self) -> dict[str, Any] | None: ...


def program_table(controller: Controller | None, table: np.ndarray) -> np.ndarray:
    """The run's own copy of a program table, with the spare rows its supervisor may fill
    (a redistribution's :data:`ATTEMPT_ROWS` per attempt): zero-length coasts at the end."""
    table = np.array(table, dtype=float).reshape(-1, 8)
    attempts = int(controller.redistribute_attempts) if isinstance(controller, SpinSupervisor) else 0
    if attempts == 0:
        return table
    spare = np.zeros((ATTEMPT_ROWS * attempts, 8))
    spare[:, START] = table[-1, START] + table[-1, DURATION]
    spare[:, KIND] = _COAST
    return np.vstack([table, spare])


def used_rows(table: np.ndarray) -> np.ndarray:
    """The rows of a program table that run: not the spare zero-length rows at its end."""
    return table[table[:, DURATION] > 0]


def supervisor_for(
    controller: Controller | None, program: np.ndarray, *, sample_dt: float
) -> Supervisor | None:
    """The supervisor a controller brings (None: it brings none) over this program table,
    which it will rewrite in place, called every ``sample_dt`` (s)."""
    if isinstance(controller, SpinSupervisor):
        return SpinSupervision(controller, program, sample_dt=sample_dt)
    return None


def end_speed(row: np.ndarray) -> float:
    """The reference at the end of a table row (rpm): a hold's speed, a ramp's target, 0 else."""
    if row[KIND] == _HOLD:
        return float(row[SPEED])
    if row[KIND] == _RAMP:
        return float(row[TO])
    return 0.0


class SpinSupervision:
    """The spin supervisor over one run's program table (rewritten in place)."""

    def __init__(self, gains: SpinSupervisor, program: np.ndarray, *, sample_dt: float = 0.01) -> None:
        self.gains, self.program = gains, program
        self.rows = int(np.count_nonzero(program[:, DURATION] > 0))  # the rows in use
        if self.rows + ATTEMPT_ROWS * int(gains.redistribute_attempts) > program.shape[0]:
            raise ValueError("the program table has no spare rows for the attempts (program_table)")
        self.added_s = 0.0
        self.attempts: list[dict[str, Any]] = []
        self.plateau = self._find_plateau()
        self._move_plateau(gains.distribution_rpm)
        start, duration = program[self.plateau, START], program[self.plateau, DURATION]
        self.window = (start + gains.settle_s, start + gains.settle_s + gains.measure_s)
        if self.window[1] > start + duration + 1e-9:
            raise InputError(
                "controller.measure_s",
                gains.measure_s,
                f"a window that fits the {gains.plateau_rpm:g} rpm plateau: settle_s + measure_s "
                f"<= its {duration:g} s",
            )
        if gains.measure_s < 10 * sample_dt:
            raise InputError(
                "controller.measure_s",
                gains.measure_s,
                f"at least 10 speed samples: >= {10 * sample_dt:g} s with a sample every {sample_dt:g} s",
            )
        self._samples: list[float] = []
        self._decision: dict[str, Any] | None = None

    def _find_plateau(self) -> int:
        """The first hold at plateau_rpm that a faster segment follows."""
        p, target = self.program, self.gains.plateau_rpm
        for i in range(self.rows - 1):
            if p[i, KIND] == _HOLD and abs(p[i, SPEED] - target) < 1e-6:
                later = [max(abs(p[j, SPEED]), abs(p[j, TO])) for j in range(i + 1, self.rows)]
                if max(later) > target:
                    return i
        raise InputError(
            "program",
            "(its segments)",
            f"a hold at controller.plateau_rpm = {target:g} rpm followed by a faster segment "
            "(the spin_supervisor measures the ripple there)",
        )

    def _move_plateau(self, rpm: float) -> None:
        """Run the plateau (and a ramp into it) at ``rpm``: rows still in the future (t = 0)."""
        p, i = self.program, self.plateau
        p[i, SPEED] = rpm
        if i > 0 and p[i - 1, KIND] == _RAMP and abs(p[i - 1, TO] - self.gains.plateau_rpm) < 1e-6:
            p[i - 1, TO] = rpm
        for j in range(max(i, 1), self.rows):
            p[j, SPEED0] = end_speed(p[j - 1])

    def on_sample(self, time_s: float, drum_speed_rpm: float) -> None:
        if self._decision is not None:
            return
        begin, end = self.window
        if time_s < begin - 1e-9:
            return
        if time_s < end - 1e-9:
            self._samples.append(drum_speed_rpm)
            return
        self._decide(time_s)

    def ripple_std_rpm(self) -> float:
        """Eq. 3.13: the deviation of |w| about the reference, rpm, over the samples so far."""
        w = np.abs(np.asarray(self._samples, float))
        return float(np.sqrt(np.mean((w - self.gains.distribution_rpm) ** 2))) if w.size else math.nan

    def _decide(self, now: float) -> None:
        g, p, i = self.gains, self.program, self.plateau
        std = self.ripple_std_rpm()
        estimate = g.estimate(std)
        cap = g.cap_rpm(estimate)
        top = max(end_speed(p[j]) for j in range(i + 1, self.rows))
        attempt = {
            "time_s": float(now),
            "ripple_std_rpm": float(std),
            "estimated_unbalance_kg_m": estimate,
            "spin_cap_rpm": cap,
        }
        if cap < top and len(self.attempts) < g.redistribute_attempts:
            self.attempts.append({**attempt, "action": "redistribute"})
            self._redistribute(now)
            return
        self.attempts.append({**attempt, "action": "spin" if cap > g.distribution_rpm else "refuse"})
        refused = cap <= g.distribution_rpm
        saved = 0.0
        if g.cut_plateau:
            saved += self._shorten(i, now - p[i, START])
        for j in range(i + 1, self.rows):
            if refused:  # the drum coasts from the plateau
                p[j, KIND], p[j, SPEED], p[j, TO] = _COAST, 0.0, 0.0
            p[j, SPEED] = math.copysign(min(abs(p[j, SPEED]), cap), p[j, SPEED])
            p[j, TO] = math.copysign(min(abs(p[j, TO]), cap), p[j, TO])
            p[j, SPEED0] = end_speed(p[j - 1])
            if p[j, KIND] == _RAMP and g.ramp_rpm_per_s > 0:
                steep = abs(p[j, TO] - p[j, SPEED0]) / g.ramp_rpm_per_s
                saved += self._shorten(j, min(p[j, DURATION], steep))
        last = self.rows - 1
        braked = bool(g.brake and not refused and last > i and p[last, KIND] == _COAST)
        braked = braked and end_speed(p[last - 1]) > g.distribution_rpm
        if g.brake and refused:  # brake from the plateau to rest, then the motor is off
            p[i + 1, KIND], p[i + 1, TO], p[i + 1, SPEED0] = _RAMP, 0.0, g.distribution_rpm
            if g.ramp_rpm_per_s > 0:
                saved += self._shorten(i + 1, min(p[i + 1, DURATION], g.distribution_rpm / g.ramp_rpm_per_s))
            braked = True
        elif braked:  # the run-down: a ramp to rest (the drive brakes), as steep as the ramps up;
            # the program then ends early, and after its end the motor is off (at rest)
            p[last, KIND], p[last, TO], p[last, SPEED0] = _RAMP, 0.0, end_speed(p[last - 1])
            if g.ramp_rpm_per_s > 0:
                p[last, DURATION] = min(p[last, DURATION], p[last, SPEED0] / g.ramp_rpm_per_s)
        self._decision = {
            "time_s": float(now),
            "samples": len(self._samples),
            "distribution_rpm": float(g.distribution_rpm),
            "ripple_std_rpm": float(std),
            "estimated_unbalance_kg_m": estimate,
            "spin_cap_rpm": cap,
            "program_top_rpm": top,
            "spin_refused": bool(refused),
            "spin_rpm": 0.0 if refused else min(top, cap),
            "time_saved_s": float(saved),
            "braked": braked,
            "redistributions": len(self.attempts) - 1,
            "attempts": self.attempts,
            "time_added_s": float(self.added_s),
        }

    def _redistribute(self, now: float) -> None:
        """Leave the plateau now for a redistribution: down to the tumble, the tumble, the
        distribution ramp back, and a new plateau long enough for the next estimate; the
        rest of the program moves later by their length, less what was left of the plateau."""
        g, p, i = self.gains, self.program, self.plateau
        # down at the supervisor's ramp rate (1 s where it keeps the program's ramps: 0)
        down = (
            abs(g.distribution_rpm - g.redistribute_rpm) / g.ramp_rpm_per_s if g.ramp_rpm_per_s > 0 else 1.0
        )
        up = abs(g.distribution_rpm - g.redistribute_rpm) / g.distribution_ramp_rpm_per_s
        plateau = g.settle_s + g.measure_s + 1e-6  # the window ends inside it
        rows = np.zeros((ATTEMPT_ROWS, 8))
        rows[:, KIND] = (_RAMP, _HOLD, _RAMP, _HOLD)
        rows[:, DURATION] = (down, g.redistribute_s, up, plateau)
        rows[:, SPEED] = (0.0, g.redistribute_rpm, 0.0, g.distribution_rpm)
        rows[:, TO] = (g.redistribute_rpm, 0.0, g.distribution_rpm, 0.0)
        rows[:, SPEED0] = (g.distribution_rpm, g.redistribute_rpm, g.redistribute_rpm, g.distribution_rpm)
        left = float(p[i, START] + p[i, DURATION] - now)  # of the plateau, not run
        p[i, DURATION] -= left
        rows[:, START] = now + np.concatenate([[0.0], np.cumsum(rows[:-1, DURATION])])
        added = float(rows[:, DURATION].sum()) - left
        tail = p[i + 1 : self.rows].copy()
        tail[:, START] += added
        p[i + 1 : i + 1 + ATTEMPT_ROWS] = rows
        p[i + 1 + ATTEMPT_ROWS : self.rows + ATTEMPT_ROWS] = tail
        self.rows += ATTEMPT_ROWS
        end = p[self.rows - 1, START] + p[self.rows - 1, DURATION]
        p[self.rows :, START] = end  # the spare rows stay after the end
        self.added_s += added
        self.plateau = i + ATTEMPT_ROWS
        start = p[self.plateau, START]
        self.window = (start + g.settle_s, start + g.settle_s + g.measure_s)
        self._samples = []

    def _shorten(self, row: int, duration: float) -> float:
        """Give row ``row`` this duration (s), move the later rows earlier and lengthen the
        final segment by as much where it is a coast or a hold (the program keeps its length:
        a run that ends on the spin keeps spinning to its end, and does not coast through the
        resonance with the motor off); returns the time saved."""
        p, last = self.program, self.rows - 1
        saved = float(max(0.0, p[row, DURATION] - duration))
        p[row, DURATION] -= saved
        p[row + 1 : self.rows, START] -= saved
        if p[last, KIND] in (_COAST, _HOLD) and row != last:
            p[last, DURATION] += saved
        return saved

    def decision(self) -> dict[str, Any] | None:
        return None if self._decision is None else dict(self._decision)
