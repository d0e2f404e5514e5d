"""``spin``'s walk is measured after the settle: the start transient (the drum starting at full
speed from rest kicks the cabinet) is reported apart, not counted as walk."""

from __future__ import annotations

import numpy as np
import pytest

from washsim3d.studies import steady


def _state(settle_s: float) -> steady.SteadyState:
    time = np.arange(601) * 0.01  # 6 s
    x = np.where(time < 1.0, 0.05 * time, 0.05) + np.where(time > 4.0, 1e-4 * (time - 4.0), 0.0)
    position = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    yaw = np.where(time < 1.0, -0.2 * time, -0.2)
    zeros = np.zeros(3)
    return steady.SteadyState(
        speed_rpm=1000.0,
        tub_amplitude=zeros,
        tub_rotation_amplitude=zeros,
        time=time,
        tub_displacement=np.zeros((len(time), 3)),
        cabinet_position=position,
        cabinet_yaw=yaw,
        settle_s=settle_s,
    )


def test_the_kick_before_the_settle_is_not_walk():
    row = _state(4.0).as_dict()
    assert row["cabinet_walk_m"] == pytest.approx(1e-4 * 2.0, rel=1e-9)  # 4 s to 6 s only
    assert row["start_walk_m"] == pytest.approx(0.05, rel=1e-6)
    assert row["start_yaw_rad"] == pytest.approx(-0.2, rel=1e-6) and row["cabinet_yaw_rad"] == 0.0


def test_without_a_settle_everything_is_walk():
    row = _state(0.0).as_dict()
    assert row["start_walk_m"] == 0.0
    assert row["cabinet_walk_m"] == pytest.approx(0.05 + 2e-4, rel=1e-6)
