#!/usr/bin/env bash
# The docs' results pages, regenerated: each study run (or its finished run directory under
# runs/ reused), then `washsim3d report` writes its page and figures into docs/results/.
#   docs/results/regenerate.sh           # reuse finished runs (a sweep resumes its missing points)
#   FRESH=1 docs/results/regenerate.sh   # rerun everything (main job ~2 min, sweep ~7-18 min on 2 cores)
#   EVALUATE=1 docs/results/regenerate.sh   # and the controllers on 128 held-out cases (512 runs,
#                                          # about 80 min on 2 cores, and 1792 more, about 3.1 h;
#                                          # finished runs are kept)
#   LAUNDRY=1 docs/results/regenerate.sh    # and the laundry distribution over 64 seeds, its
#                                          # dependence (24 runs), and the spin supervisors on
#                                          # 32 held-out laundry loads (96 runs; about 100 min
#                                          # on 2 cores in all)
set -euo pipefail
cd "$(dirname "$0")/../.."
ws=.venv/bin/washsim3d
if [ "${FRESH:-0}" = 1 ]; then
  rm -rf runs/walk_nominal runs/walk_unbalance runs/evaluate_held_out_n128 runs/evaluate_held_out_n128_more runs/laundry_distribution \
    runs/laundry_dependence runs/evaluate_held_out_laundry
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
# the other laws on the same 128 cases, in a directory of their own (passive again: the same
# numbers, the runs are deterministic); about 3.1 h on 2 cores
C=experiments/controllers
more=passive,$C/sky_ground_hybrid_designed.toml,skyhook_on_off,groundhook,$C/mr_constant_2_25v.toml,\
$C/acceleration_feedback_scheduled.toml,skyhook_continuous,clipped_optimal,lyapunov,bang_bang,$C/mr_constant_0v.toml,\
$C/acceleration_feedback_designed_32.toml,$C/sky_ground_hybrid_designed_32.toml,$C/mr_schedule_designed_32.toml
if [ "${EVALUATE:-0}" = 1 ]; then
  nice -n 10 $ws evaluate experiments/ensembles/held_out.toml --cases 128 --workers 2 \
    --controllers "$more" --out runs/evaluate_held_out_n128_more
fi
if [ -f runs/evaluate_held_out_n128_more/evaluate.csv ]; then
  $ws report runs/evaluate_held_out_n128_more --out docs/results/held_out_n128_more
fi

# issue 24: the unbalance the distribution leaves, what it depends on, the ripple estimator on
# it, and the spin supervisors on held-out laundry loads (against a fixed 1000 rpm spin)
supervisors=experiments/controllers/supervisor_designed.toml,\
experiments/controllers/supervisor_designed_redistributing.toml
if [ "${LAUNDRY:-0}" = 1 ]; then
  nice -n 10 $ws evaluate experiments/ensembles/held_out_laundry.toml --cases 32 --workers 2 \
    --controllers "$supervisors" --reference experiments/controllers/supervisor_designed_fixed_1000.toml \
    --out runs/evaluate_held_out_laundry
  nice -n 10 $ws sweep experiments/laundry_distribution_sweep.toml --out runs/laundry_distribution --workers 2
  nice -n 10 $ws sweep experiments/laundry_dependence_sweep.toml --out runs/laundry_dependence --workers 2
fi
for study in laundry_distribution laundry_dependence; do
  if [ -f runs/$study/results.csv ]; then
    $ws report runs/$study --out docs/results/$study
  fi
done
if [ -f runs/evaluate_held_out_laundry/evaluate.csv ]; then
  $ws report runs/evaluate_held_out_laundry --out docs/results/held_out_laundry
fi

# the README's controller and supervisor tables, from the pages (tests/docs/test_readme.py checks them)
.venv/bin/python docs/results/readme_table.py --write > /dev/null
