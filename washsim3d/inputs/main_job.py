"""The main job (experiments/walk_nominal.toml) and the machine it runs: the one default of
every command that takes ``--params``, read from the scenario file so that the file stays the
one place that names it."""

from __future__ import annotations

import functools
import tomllib

from washsim3d.inputs.programs import EXPERIMENT_DIR

MAIN_SCENARIO = EXPERIMENT_DIR / "walk_nominal.toml"
"""The main job's scenario (README, "Quick start")."""


@functools.cache
def main_machine() -> str:
    """The parameter set the main job runs (its ``[machine] params``)."""
    with MAIN_SCENARIO.open("rb") as f:
        return tomllib.load(f)["machine"]["params"]
