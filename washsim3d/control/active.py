"""The active laws: acceleration feedback and repetitive control (thesis ch. 5), their speed
windows and force limit, and the thesis's loop analysis of them (eqs. 5.11-5.18).

Each is a :class:`~washsim3d.control.controllers.Controller` whose force law is one of the
scalar functions of :mod:`washsim3d.control.controllers` (``acceleration_feedback``,
``repetitive``, ``shaped_force``), the same code the native control callback compiles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from washsim3d.control.controllers import (
    LAW_ACCELERATION_FEEDBACK,
    LAW_REPETITIVE,
    Command,
    Controller,
    Measurements,
    acceleration_feedback,
    repetitive,
    shaped_force,
)
from washsim3d.errors import InputError
from washsim3d.machine.drive import MAX_SPEED_RPM
from washsim3d.machine.params import SdofParams
from washsim3d.quantities import quantity

AF_WINDOW = {"speed_on_rpm": 100.0, "speed_off_rpm": 250.0, "fade_rpm": 30.0}
"""rpm: acceleration feedback's speed window (:func:`speed_weight`): fully on over 130-220 rpm,
smoothstep fades over 100-130 and 220-250 rpm, off in the 52 rpm tumble, the 100 rpm plateau
and the 1000 rpm spin. From ``washsim3d modes --params thesis_2002_friction`` (tub modes
70-152 rpm, bounce 152 rpm; the cabinet rocks at 1544 rpm) and the SDOF reduction
(M = 61 kg, k = 16 kN/m): the law adds K = 170 kg, which moves the bounce down to 78 rpm,
so it lowers the amplitude only above sqrt(2 k / (2 M + K)) = 100 rpm; above
sqrt(2) x 152 = 215 rpm the passive machine isolates, and the force the added mass hands
the cabinet, K/(M + K) of the unbalance force at spin, exceeds the passive one from about
250 rpm. In the default program (experiments/programs/default_1000.toml) the window is
the ramp's 100-250 rpm stretch (7.5 s at 20 rpm/s). The lower edge is the SDOF's: single
3D runs on the older machine did not separate it from a window on at the 100 rpm plateau
(docs/topics/active-control.md)."""
REPETITIVE_WINDOW = {"speed_on_rpm": 60.0, "speed_off_rpm": 250.0, "fade_rpm": 30.0}
"""rpm: repetitive control's speed window: fully on over 90-220 rpm, faded in over 60-90 rpm
(above the 52 rpm tumble, below the first tub mode at 70 rpm) and out over 220-250 rpm.
Holding the tub still hands the cabinet the unbalance force itself (transmissibility 1),
less than the passive machine passes below sqrt(2) x 152 = 215 rpm (the bounce) and more
above it: at the 1000 rpm spin the passive suspension passes about 3 % of it."""
FORCE_LIMIT_N = 300.0
"""N per actuator: the stated actuator force (one on each damper), saturating."""
DEFAULT_LEAN = 0.9063077870366499
"""cos of the dampers' lean from vertical on the thesis machines (thesis_2002: 25 deg); a
controller built by washsim3d.control.design takes its machine's own."""


_THESIS_5 = "thesis eqs. 5.1-5.3"
_WINDOW = "the active laws' speed window (AF_WINDOW, REPETITIVE_WINDOW)"


def _rpm(default: float, **bounds: float) -> float:
    """A speed of the active laws' window: within the machine's rated maximum."""
    return quantity(default, unit="rpm", source=_WINDOW, le=MAX_SPEED_RPM, **bounds)


def _gain(default: float = 170.0) -> float:
    return quantity(default, unit="kg", source=_THESIS_5 + " (K, the added mass)", ge=0.0)


def _tau(default: float = 0.0002) -> float:
    return quantity(default, unit="s", source=_THESIS_5 + " (the accelerometer's filter)", gt=0.0)


def _ctrl_dt(default: float = 5e-5) -> float:
    return quantity(default, unit="s", source="dt < 2 tau / (1 + K/M) (the loop's stability)", gt=0.0)


def _force_limit() -> float:
    return quantity(FORCE_LIMIT_N, unit="N", source="the stated actuator force", gt=0.0, le=10_000.0)


def _lean() -> float:
    return quantity(DEFAULT_LEAN, unit="1", source="the dampers' vertical cosine", gt=0.0, le=1.0)


def _check_window(c: Controller) -> None:
    """The active laws' cross-field rule: the window closes after it opens (the ranges are
    the fields' own, checked by Controller.__post_init__)."""
    if not c.speed_off_rpm > c.speed_on_rpm:
        raise InputError(f"{c.name}.speed_off_rpm", c.speed_off_rpm, f"a finite number > {c.speed_on_rpm:g}")


def _schedule_constants(c: Controller) -> list[float]:
    """[on rpm, off rpm, fade rpm, total vertical force limit N] (ACTIVE_CONSTANTS order)."""
    return [c.speed_on_rpm, c.speed_off_rpm, c.fade_rpm, 2.0 * c.lean * c.force_limit_n]


@dataclass
class AccelerationFeedback(Controller):
    """Active force F = -K a_f, a_f the accelerometer through H(s) = 1/(tau s + 1) (eqs. 5.1-5.3).

    It adds K to the suspended mass: (M + K) x'' + c x' + k x = d (eq. 5.3). The filter is
    integrated exactly over each control step; the loop needs a step dt < 2 tau / (1 + K/M).

    Scheduled over the drum speed the encoder measures (:func:`speed_weight`: on through
    the resonance range, faded out before the spin) and limited to ``force_limit_n`` per
    actuator (the force is split over the two dampers, each leaning ``lean`` from vertical;
    :func:`shaped_force`).
    """

    gain: float = _gain()
    tau: float = _tau()
    ctrl_dt: float = _ctrl_dt()
    speed_on_rpm: float = _rpm(AF_WINDOW["speed_on_rpm"], ge=0.0)
    speed_off_rpm: float = _rpm(AF_WINDOW["speed_off_rpm"], gt=0.0)
    fade_rpm: float = _rpm(AF_WINDOW["fade_rpm"], gt=0.0)
    force_limit_n: float = _force_limit()
    lean: float = _lean()
    name: str = "acceleration_feedback"
    semi_active = False

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_window(self)
        self.filtered = 0.0  # the accelerometer through H(s), m/s^2

    def reset(self) -> None:
        self.filtered = 0.0

    def __call__(self, m: Measurements) -> Command:
        self.filtered, force = acceleration_feedback(
            m.tub_acceleration, self.filtered, self.gain, self.tau, self.ctrl_dt
        )
        return Command(force=shaped_force(force, m.drum_speed, self.kernel()[1]))

    def kernel(self) -> tuple[int, np.ndarray]:
        return LAW_ACCELERATION_FEEDBACK, np.array(
            [self.gain, self.tau, self.ctrl_dt, *_schedule_constants(self)], float
        )


@dataclass
class Repetitive(Controller):
    """Repetitive control (Srinivasan 1991; thesis eqs. 5.4-5.21) on the acceleration loop.

    e = -K a is the P-loop force; the repetitive signal v(t) = q * [v(t - T_D) + b e (t - T_D)]
    with q(s) = 1/(0.001 s + 1) and b(s) = (1 + G_p)/G_p; the force is e + v. With
    G_p = K s^2 / (M s^2 + c s + k) (eq. 5.13), b e = -[(M + K) x'' + c x' + k x], measurable
    from the tub's acceleration, velocity and displacement, so b needs no improper filter.
    T_D is one drum revolution at the present speed (the delay line follows the speed).

    The delay line is a ring buffer of one value a control step, long enough for one
    revolution at ``speed_on_rpm`` (below it the law is off), held in the law's constants
    array after the constants (:data:`REP_BUFFER`), so the compiled element step carries it
    (:func:`repetitive`). Scheduled and force-limited as :class:`AccelerationFeedback`;
    the repetitive signal is clipped to the force limit (no wind-up) and what enters the
    delay line is scaled by the schedule, so outside the window the line empties.
    """

    sdof: SdofParams = field(default_factory=SdofParams)
    # the P loop's gains: AccelerationFeedback's declarations (the helpers above)
    gain: float = _gain()
    tau: float = _tau()
    q_tau: float = quantity(0.001, unit="s", source="thesis eq. 5.20 (q(s) = 1/(0.001 s + 1))", gt=0.0)
    ctrl_dt: float = _ctrl_dt()
    speed_on_rpm: float = _rpm(REPETITIVE_WINDOW["speed_on_rpm"], ge=0.0)
    speed_off_rpm: float = _rpm(REPETITIVE_WINDOW["speed_off_rpm"], gt=0.0)
    fade_rpm: float = _rpm(REPETITIVE_WINDOW["fade_rpm"], gt=0.0)
    force_limit_n: float = _force_limit()
    lean: float = _lean()
    name: str = "repetitive"
    semi_active = False

    MAX_DELAY_SAMPLES = 2_000_000
    """The longest delay line (16 MB): one revolution at speed_on_rpm over ctrl_dt."""

    def __post_init__(self) -> None:
        super().__post_init__()
        _check_window(self)
        slowest = max(self.speed_on_rpm, 1e-9)
        if 60.0 / slowest / self.ctrl_dt + 2 > self.MAX_DELAY_SAMPLES:
            raise InputError(
                f"{self.name}.speed_on_rpm",
                self.speed_on_rpm,
                f"a speed whose revolution spans at most {self.MAX_DELAY_SAMPLES} control steps "
                f"(>= {60.0 / (self.MAX_DELAY_SAMPLES - 2) / self.ctrl_dt:.3g} rpm "
                f"at ctrl_dt = {self.ctrl_dt:g} s)",
            )
        self.reset()

    def delay_samples(self) -> int:
        """Length of the delay line: one revolution at speed_on_rpm, in control steps, + 2."""
        return int(math.ceil(60.0 / self.speed_on_rpm / self.ctrl_dt)) + 2

    def reset(self) -> None:
        self.filtered = 0.0  # the P loop's filtered acceleration, m/s^2
        self._k = self.kernel()[1]  # constants, then the delay line (emptied)

    def __call__(self, m: Measurements) -> Command:
        self.filtered, force = repetitive(
            m.tub_acceleration, self.filtered, m.drum_speed, m.tub_displacement, m.tub_velocity, self._k
        )
        return Command(force=force)

    def kernel(self) -> tuple[int, np.ndarray]:
        p, n = self.sdof, self.delay_samples()
        head = [self.gain, self.tau, self.ctrl_dt, *_schedule_constants(self)]
        head += [self.q_tau, p.mass, p.damping, p.stiffness, float(n), 0.0, 0.0, 0.0]
        return LAW_REPETITIVE, np.concatenate([np.array(head, float), np.zeros(n)])


def regeneration_spectrum(
    omega: np.ndarray,
    p: SdofParams,
    *,
    gain: float = AccelerationFeedback.gain,
    q_tau: float = Repetitive.q_tau,
) -> np.ndarray:
    """R(w) = |q (1 - b G_p / (1 + G_p))| (eq. 5.11) for the thesis's q and b (eqs. 5.20-5.21)."""
    s = 1j * np.asarray(omega)
    g_p = gain * s**2 / (p.mass * s**2 + p.damping * s + p.stiffness)
    q = 1.0 / (q_tau * s + 1.0)
    b = (1.0 + g_p) / g_p
    return np.abs(q * (1.0 - b * g_p / (1.0 + g_p)))


def sensitivity(
    omega: np.ndarray,
    p: SdofParams,
    *,
    gain: float = AccelerationFeedback.gain,
    q_tau: float = Repetitive.q_tau,
    period: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """|S| without and with repetitive control (eqs. 5.14-5.18; thesis Fig. 5.13).

    S = 1/(1 + G_p) = (M s^2 + c s + k)/((M + K) s^2 + c s + k) (acceleration loop), and
    S_R = S M_s with M_s = 1/(1 + q e^{-s T} b G_p / (1 + G_p)) ... = 1 - q e^{-sT} for the
    thesis's b; T is the delay (one revolution)."""
    s = 1j * np.asarray(omega)
    g_p = gain * s**2 / (p.mass * s**2 + p.damping * s + p.stiffness)
    q = 1.0 / (q_tau * s + 1.0)
    b = (1.0 + g_p) / g_p
    delay = np.exp(-s * period) if period is not None else 1.0
    plain = 1.0 / (1.0 + g_p)
    with_rc = plain / (1.0 + q * delay * b * g_p / ((1.0 + g_p) * (1.0 - q * delay)))
    return np.abs(plain), np.abs(with_rc)
