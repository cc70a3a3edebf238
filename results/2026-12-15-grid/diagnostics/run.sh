#!/usr/bin/env bash
# Predator-prey diagnostic of the grid (protocol in ../README.md, "Predator-prey with ρ = 0"):
# R-MADDPG with the pessimism removed (algorithm.nature_rho=0: the learned reward model only),
# both teams, λ = 2, seeds 201-203, 60,000 episodes, the grid's settings otherwise; then the
# rho0 predators against every MADDPG prey of the grid and the rho0 prey against every MADDPG
# predator team (3 x 3 each, 1,000 episodes). Resumable: finished runs have DONE.
#   BUILD_DIR=build results/2026-12-15-grid/diagnostics/run.sh
set -euo pipefail
cd "$(dirname "$0")/../../.."
BUILD=${BUILD_DIR:-build}
source scripts/lib/runs.sh
G=results/2026-12-15-grid
D=$G/diagnostics
SEEDS="201 202 203"
pids=()
for s in $SEEDS; do
  dir=$D/runs/simple_tag/RMADDPG_rho0_lambda2_seed$s
  [[ -f $dir/DONE ]] && continue
  rm -rf "$dir"
  train_run "$dir" 60000 "env.scenario=simple_tag,algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX,algorithm.nature_rho=0,env.reward_uncertainty.lambda=2,seed=$s" &
  pids+=($!)
  if ((${#pids[@]} >= 2)); then wait "${pids[0]}" || true; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || true; done
for s in $SEEDS; do [[ -f $D/runs/simple_tag/RMADDPG_rho0_lambda2_seed$s/DONE ]] || { echo "diagnostic: seed $s did not finish" >&2; exit 1; }; done
for i in $SEEDS; do for j in $SEEDS; do
  eval_json "$D/eval/MADDPG_vs_RMADDPG_rho0/s${i}_s${j}.json" "$G/runs/simple_tag/MADDPG_lambda2_seed$i" \
    "$D/runs/simple_tag/RMADDPG_rho0_lambda2_seed$j" 2 1000 diagnostic
  eval_json "$D/eval/RMADDPG_rho0_vs_MADDPG/s${i}_s${j}.json" "$D/runs/simple_tag/RMADDPG_rho0_lambda2_seed$i" \
    "$G/runs/simple_tag/MADDPG_lambda2_seed$j" 2 1000 diagnostic
done; done
echo "diagnostic: done"
