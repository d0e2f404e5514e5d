"""washsim3d: 3D multibody study tool for the vibration and walk of front-loading washers.

The Python front door (:mod:`washsim3d.api`)::

    import washsim3d as ws

    run = ws.run("experiments/walk_nominal.toml")        # summary, trajectory, paths
    print(run.summary["walk_m"])
    frame = run.trajectory.to_dataframe()                 # pandas, index time [s]
    params = ws.parameter_set("thesis_2002_friction")
    sim = ws.Simulation(params, hold_rpm=180.0)           # the machine in time
    trajectory = sim.run(2.0)

``ws.load_scenario``, ``ws.sweep``, ``ws.evaluate`` and ``ws.Trajectory`` complete it. The
names are loaded on first use, so ``import washsim3d`` (and the CLI's start) stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "load_scenario": "washsim3d.api",
    "run": "washsim3d.api",
    "sweep": "washsim3d.api",
    "evaluate": "washsim3d.api",
    "parameter_set": "washsim3d.api",
    "Run": "washsim3d.api",
    "Simulation": "washsim3d.sim.simulation",
    "Trajectory": "washsim3d.trajectory",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:  # PEP 562: the front door's names, imported when first used
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'washsim3d' has no attribute {name!r}")
