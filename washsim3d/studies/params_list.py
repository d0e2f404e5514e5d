"""``washsim3d params``: every settable machine parameter (a path ``--set`` and a scenario's
``[machine] set`` take) with its value in a parameter set, its unit, its allowed range and
where the value comes from: the field's own source where the set keeps the default, else the
parameter set that changes it (with its reason where the set records one)."""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

from washsim3d.machine import parameter_sets
from washsim3d.machine.params import MachineParams
from washsim3d.quantities import allowed_text, describe

_REASONS = {
    "thesis_2002_designed": {
        path: "mjcf/washer/README.md, 'The designed machine'" for path in parameter_sets.DESIGNED_CHANGES
    },
    "turkay_1995": parameter_sets.TURKAY_1995_SOURCES,
}
"""The reasons a parameter set records for the values it changes (the rest are derived in its
function, washsim3d.machine.parameter_sets)."""


def _meta(params: Any, path: str) -> dict[str, Any]:
    *parents, name = path.split(".")
    for part in parents:
        params = getattr(params, part)
    return dict(next(f for f in dataclasses.fields(params) if f.name == name).metadata)


@functools.cache
def _defaults() -> dict[str, Any]:
    """The field defaults, by path (MachineParams())."""
    return {path: value for path, value, _, _ in describe(MachineParams())}


def rows(params: MachineParams, changes: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """One row per settable path: path, value, unit, allowed, source (``changes``: the --set
    paths, sourced as such)."""
    changes = changes or {}
    reasons = _REASONS.get(params.name, {})
    out = []
    for path, value, unit, source in describe(params):
        meta = _meta(params, path)
        what = "whole number" if isinstance(value, int) and not isinstance(value, bool) else "number"
        if path in changes:
            source = "--set"
        elif value != _defaults()[path]:
            reason = reasons.get(path)
            source = f"parameter set {params.name}" + (
                f": {reason}"
                if reason
                else f" (washsim3d.machine.parameter_sets.{params.name} and the sets it builds on)"
            )
        out.append(
            {
                "path": path,
                "value": list(value) if isinstance(value, tuple) else value,
                "unit": unit if unit not in ("", "1") else "",
                "allowed": allowed_text(meta, what=what),
                "source": source,
            }
        )
    return out


def _shown(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return ",".join(_shown(v) for v in value)
    return str(value)


def table(found: list[dict[str, Any]]) -> list[str]:
    """The lines ``washsim3d params`` prints: path, value and unit, allowed, source."""
    width = max(len(r["path"]) for r in found)
    lines = [f"{'path':<{width}}  {'value':>12} {'unit':<14} {'allowed':<34} source"]
    for r in found:
        lines.append(
            f"{r['path']:<{width}}  {_shown(r['value']):>12} {r['unit']:<14} {r['allowed']:<34} {r['source']}"
        )
    return lines
