"""Unit conversions used across the package (the ground floor: imports nothing)."""

from __future__ import annotations

import math

RPM = 2.0 * math.pi / 60.0
"""rad/s per rpm: omega [rad/s] = speed [rpm] * RPM."""
