"""What a resumable study was started with, kept in its directory and compared on a resume.

A sweep (its base scenario as run), an evaluation (its ``ensemble_base.toml``) and a design
(its spec, the training ensemble's draw, cases and seed) store their setup the first time
they run in a directory; started again there with another setup they are refused with
exit 2 and one line naming the first difference (issue 27: a resume must not mix two
setups in one table).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from washsim3d.errors import InputError
from washsim3d.files import write_text


def _short(value: Any) -> str:
    text = json.dumps(value, sort_keys=True, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


def _same(a: Any, b: Any) -> bool:
    """Equal as TOML/JSON values: 1 and 1.0 alike, True and 1 not, NaN equal to NaN."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a == b
    return type(a) is type(b) and a == b


def first_difference(old: Any, new: Any, path: str = "") -> str | None:
    """The first place where ``new`` differs from ``old`` (dotted keys, ``[i]`` indices), as
    ``"floor.mu: 0.3 then, 0.6 now"``; None where they are the same."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in list(old) + [k for k in new if k not in old]:
            here = f"{path}.{key}" if path else str(key)
            if key not in new:
                return f"{here}: {_short(old[key])} then, absent now"
            if key not in old:
                return f"{here}: absent then, {_short(new[key])} now"
            found = first_difference(old[key], new[key], here)
            if found is not None:
                return found
        return None
    if isinstance(old, list) and isinstance(new, list):
        for i, (a, b) in enumerate(zip(old, new, strict=False)):
            found = first_difference(a, b, f"{path}[{i}]")
            if found is not None:
                return found
        if len(old) != len(new):
            return f"{path or 'the list'}: {len(old)} values then, {len(new)} now"
        return None
    if _same(old, new):
        return None
    return f"{path or 'the value'}: {_short(old)} then, {_short(new)} now"


def check_setup(path: Path, setup: dict[str, Any], *, field: str, value: Any, what: str) -> None:
    """Store ``setup`` (JSON) at ``path`` the first time; later, refuse another one.

    The refusal is an :class:`InputError` on ``field`` = ``value`` naming the first
    difference. A stored file that cannot be read is refused too (naming it): the directory's
    runs cannot be told apart from another setup's.
    """
    normal = json.loads(json.dumps(setup, default=str))  # what the file will hold, tuples as lists
    if path.exists():
        try:
            stored = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise InputError(
                field, value, f"a directory whose {path.name} is readable JSON ({path}: {err})"
            ) from None
        difference = first_difference(stored, normal)
        if difference is not None:
            raise InputError(
                field,
                value,
                f"the {what} this directory was started with ({path.parent}; {difference}): "
                "the original setup to resume, or a new --out",
            )
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(normal, indent=2, sort_keys=True) + "\n")
