#!/usr/bin/env bash
# The package installed as a user installs it (non-editable, a fresh venv) runs the main job
# from another directory: a copy of experiments/walk_nominal.toml cut to a few seconds, by
# `washsim3d run` and by `ws.run(...)` in Python, which must write the same summary.json.
set -euo pipefail
cd "$(dirname "$0")/.."
where="$(mktemp -d)"
trap 'rm -rf "$where"' EXIT
python3 -m venv "$where/venv"
"$where/venv/bin/pip" install -q .
sed -e 's/^\[run\]$/[run]\nduration_s = 3.0/' -e 's/^recording = true$/recording = false/' \
  experiments/walk_nominal.toml > "$where/walk_short.toml"
cd "$where"
"$where/venv/bin/washsim3d" run walk_short.toml --out cli --json > /dev/null
"$where/venv/bin/python" - <<'PY'
import json
from pathlib import Path

import washsim3d as ws

assert "site-packages" in ws.__file__, ws.__file__  # the installed package, not a checkout
run = ws.run("walk_short.toml", "py")
cli = json.loads(Path("cli/summary.json").read_text())
assert json.loads(run.paths["summary.json"].read_text()) == cli, "ws.run and washsim3d run differ"
assert {"controller", "provenance"} <= set(cli)
print(f"installed package: the main job (3 s) runs from {Path.cwd()}; walk {cli['walk_m']:.3g} m")
PY
