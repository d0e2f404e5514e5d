"""Float noise out of a run's summary: digits that carry no information (issue 27, F17).

A time accumulated in steps of 0.25 ms reads ``2.999999999999697``, a program speed at such a
time ``172.00000000001296``, a semi-active law's mean power ``-7.1e-15`` W, a force ``-0.0``.
:func:`tidy` gives ``3.0``, ``172.0``, ``0.0`` and ``0.0``; every other number is left exactly
as it was (a value is changed only where it lies within :data:`NOISE` (relative) of a number of a
few significant digits, a time within :data:`STEP_NOISE` steps of a whole number of physics
steps, or a value below :data:`TINY` in magnitude).
"""

from __future__ import annotations

import math
from typing import Any

NOISE = 1e-12
"""Relative distance to a short number (at most :data:`DIGITS` significant digits) below
which the difference is float noise (a double holds about 16 digits; the summaries' values
are good to far fewer)."""
DIGITS = 6
STEP_NOISE = 1e-6
"""A time (a key ending in ``_s``) within this many steps of a whole number of physics steps
is that number of steps."""
TINY = 1e-12
"""Magnitude below which a value is zero: no summary quantity (m, s, N, W, J, rad) means
anything at 1e-12 of its unit."""


def tidy_number(value: float, *, step: float | None = None) -> float:
    """``value`` without float noise: zero without a sign, tiny values zero, a time (``step``
    given) near a whole number of steps that multiple, a value within NOISE of a number of at
    most DIGITS significant digits that number; any other value unchanged."""
    if not math.isfinite(value):
        return value
    if abs(value) < TINY:
        return 0.0
    if step is not None and step > 0:
        steps = value / step
        if abs(steps - round(steps)) <= STEP_NOISE:  # n steps, to the step's own decimals
            places = next((d for d in range(16) if round(step, d) == step), 15)
            return round(round(steps) * step, places) + 0.0
    for digits in range(1, DIGITS + 1):
        short = float(f"{value:.{digits}g}")
        if abs(value - short) <= NOISE * abs(value):
            return short + 0.0  # -0.0 + 0.0 is 0.0
    return value


def tidy(value: Any, *, step: float | None = None, key: str = "") -> Any:
    """Every float in a summary (nested dicts and lists) through :func:`tidy_number`; the
    values of keys ending in ``_s`` (times) also to the physics ``step``."""
    if isinstance(value, dict):
        return {k: tidy(v, step=step, key=str(k)) for k, v in value.items()}
    if isinstance(value, list):
        return [tidy(v, step=step, key=key) for v in value]
    if isinstance(value, float):
        return tidy_number(value, step=step if key.endswith("_s") else None)
    return value
