#!/usr/bin/env bash
# How far apart two runs of the same held-out cases land when the physics barely differs (issue 23):
# gravity changed by a relative 1e-6, 1e-4 and 1e-2, and the 100 rpm plateau one 0.25 ms step
# longer, each on the first CASES cases of experiments/ensembles/held_out_perturbed.toml (its
# 1e-8 on 128 cases is that file itself), each paired case by case against the unperturbed
# passive runs by docs/results/pair_evaluations.py. If the walk were chaotic, the smallest of
# them would already part the walks; if it is a smooth function of the physics, the difference
# grows with the perturbation (docs/topics/ensembles.md, "Is the walk chaotic?").
#   docs/results/sensitivity_ladder.sh [CASES]   # default 32: 4 x 32 runs, about 15 min on 2 cores
# Needs the reference: runs/evaluate_held_out_n128_more (EVALUATE=1 docs/results/regenerate.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
cases=${1:-32}
root=$(pwd)
out=runs/sensitivity_ladder
reference=runs/evaluate_held_out_n128_more
mkdir -p "$out"
base=experiments/ensembles/held_out_perturbed.toml

# one ensemble file a perturbation, written beside its runs (its paths made absolute)
variant() {  # NAME GRAVITY PROGRAM
  sed -e "s|^scenario = \"../|scenario = \"$root/experiments/|" \
    -e "s|^program = \"../programs/ensemble_spin.toml\"|program = \"$3\"|" \
    -e "s|^\"machine.set.physics.gravity\" = .*|\"machine.set.physics.gravity\" = $2|" \
    -e "s|^name = \"held_out_perturbed\"|name = \"$1\"|" "$base" >"$out/$1.toml"
}
spin=$root/experiments/programs/ensemble_spin.toml
variant g_1e-6 9.81000981 "$spin"
variant g_1e-4 9.810981 "$spin"
variant g_1e-2 9.9081 "$spin"
# the 100 rpm plateau 8 s -> 8.00025 s: every later event one step later
awk 'BEGIN{n=0} /^duration_s = 8.0$/ && !n {print "duration_s = 8.00025"; n=1; next} {print}' "$spin" \
  | sed 's/^name = "ensemble_spin"/name = "ensemble_spin_plateau_plus_one_step"/' >"$out/ensemble_spin_plus_one_step.toml"
variant plateau_plus_one_step 9.81 "$root/$out/ensemble_spin_plus_one_step.toml"

for name in g_1e-6 g_1e-4 g_1e-2 plateau_plus_one_step; do
  nice -n 10 .venv/bin/washsim3d evaluate "$out/$name.toml" --cases "$cases" --controllers passive \
    --workers 2 --out "$out/$name" >"$out/$name.log"
done
for name in g_1e-6 g_1e-4 g_1e-2 plateau_plus_one_step; do
  echo "== $name"
  .venv/bin/python docs/results/pair_evaluations.py "$reference" "$out/$name"
done
