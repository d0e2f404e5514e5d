#!/usr/bin/env bash
# The docs' results pages, regenerated: each study run (or its finished run directory under
# runs/ reused), then `washsim3d report` writes its page and figures into docs/results/.
#   docs/results/regenerate.sh           # reuse finished runs (a sweep resumes its missing points)
#   FRESH=1 docs/results/regenerate.sh   # rerun everything (main job ~2 min, sweep ~7-18 min on 2 cores)
#   EVALUATE=1 docs/results/regenerate.sh   # and the controllers on 128 held-out cases (512 runs:
#                                          # about 80 min on 2 cores; finished runs are kept)
#   LAUNDRY=1 docs/results/regenerate.sh    # and the laundry distribution over 64 seeds (about
#                                          # 11 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/../.."
ws=.venv/bin/washsim3d
if [ "${FRESH:-0}" = 1 ]; then
  rm -rf runs/walk_nominal runs/walk_unbalance runs/evaluate_held_out_n128 runs/laundry_distribution
fi

[ -f runs/walk_nominal/summary.json ] || nice -n 10 $ws run experiments/walk_nominal.toml --out runs/walk_nominal --force
nice -n 10 $ws sweep experiments/walk_unbalance_sweep.toml --out runs/walk_unbalance --workers 2

$ws report runs/walk_nominal --out docs/results/walk_nominal
$ws report runs/walk_unbalance --out docs/results/walk_unbalance

# issue 23: every controller of the page judged against passive on 128 held-out cases
controllers=passive,experiments/controllers/acceleration_feedback_designed.toml,\
experiments/controllers/repetitive_scheduled.toml,experiments/controllers/mr_schedule_designed.toml
if [ "${EVALUATE:-0}" = 1 ]; then
  nice -n 10 $ws evaluate experiments/ensembles/held_out.toml --cases 128 --workers 2 \
    --controllers "$controllers" --out runs/evaluate_held_out_n128
fi
if [ -f runs/evaluate_held_out_n128/evaluate.csv ]; then
  $ws report runs/evaluate_held_out_n128 --out docs/results/held_out_n128
fi

# issue 24: the unbalance the distribution leaves, and the ripple estimator on it
if [ "${LAUNDRY:-0}" = 1 ]; then
  nice -n 10 $ws sweep experiments/laundry_distribution_sweep.toml --out runs/laundry_distribution --workers 2
fi
if [ -f runs/laundry_distribution/results.csv ]; then
  $ws report runs/laundry_distribution --out docs/results/laundry_distribution
fi
