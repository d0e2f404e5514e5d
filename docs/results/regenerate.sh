#!/usr/bin/env bash
# The docs' results pages, regenerated: each study run (or its finished run directory under
# runs/ reused), then `washsim3d report` writes its page and figures into docs/results/.
#   docs/results/regenerate.sh           # reuse finished runs (a sweep resumes its missing points)
#   FRESH=1 docs/results/regenerate.sh   # rerun everything (main job ~2 min, sweep ~7-18 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/../.."
ws=.venv/bin/washsim3d
if [ "${FRESH:-0}" = 1 ]; then rm -rf runs/walk_nominal runs/walk_unbalance; fi

[ -f runs/walk_nominal/summary.json ] || nice -n 10 $ws run experiments/walk_nominal.toml --out runs/walk_nominal --force
nice -n 10 $ws sweep experiments/walk_unbalance_sweep.toml --out runs/walk_unbalance --workers 2

$ws report runs/walk_nominal --out docs/results/walk_nominal
$ws report runs/walk_unbalance --out docs/results/walk_unbalance
