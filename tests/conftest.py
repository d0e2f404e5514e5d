"""Process-global state must not leak out of a test (python-control's conftest pattern).

MuJoCo's control callback, the native callback's table and lock, the signal handlers and
``sys.unraisablehook`` are process-wide: a test that leaves one changed would make every
later test in the session run on it.
"""

from __future__ import annotations

import signal
import sys

import mujoco
import pytest

from washsim3d.sim import callback


@pytest.fixture(autouse=True)
def no_global_state_leaks():
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    hook = sys.unraisablehook
    yield
    assert mujoco.get_mjcb_control() is None, "a control callback was left installed"
    assert callback._TABLE[0] == 0, "the native callback's table still points at a simulation"
    assert not callback.busy(), "the callback lock is still held"
    for s, handler in handlers.items():
        assert signal.getsignal(s) is handler, f"the {signal.Signals(s).name} handler was left changed"
    assert sys.unraisablehook is hook, "sys.unraisablehook was left changed"
