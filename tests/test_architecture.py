"""The layers of DESIGN.md, kept by the import-linter contracts in pyproject.toml.

Each layer of ``washsim3d`` imports only from the layers below it (lazy imports inside
functions count too), the simulation core never imports ``viz``, and no module or
sub-package takes part in an import cycle. A change that imports upward fails here.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_linter_contracts_are_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run(
        [str(lint), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
        cwd=ROOT, capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert done.stdout.count("KEPT") == 3  # every contract ran (layers, forbidden, acyclic)


def test_every_module_of_the_package_sits_in_a_layer():
    # a new top-level module outside the layer list would escape the layers contract
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = config["contracts"][0]["layers"]
    named = {part.strip() for layer in layers for part in layer.replace("|", ":").split(":")}
    package = ROOT / "washsim3d"
    found = {f"washsim3d.{p.stem}" for p in package.glob("*.py") if p.stem != "__init__"}
    found |= {f"washsim3d.{p.name}" for p in package.iterdir() if (p / "__init__.py").exists()}
    assert found <= named, sorted(found - named)
