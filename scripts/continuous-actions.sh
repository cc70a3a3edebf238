#!/usr/bin/env bash
# MADDPG with CONTINUOUS actions against MADDPG with DISCRETE ones on simple_spread at
# lambda 0: seeds 201-203, 60,000 episodes each, the default configuration (openai-tf preset;
# CONTINUOUS explores with the default N(0, 0.1) noise). Each run is evaluated on itself
# (1,000 episodes, deterministic actions); scripts/continuous_report.py writes OUT/README.md.
#
#   scripts/continuous-actions.sh --build BUILD_DIR [--out DIR] [--jobs 1] [--episodes 60000]
#       [--train_only | --eval_only]
#
# Resumable: runs with DONE and evaluations already written are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=results/2026-12-21-continuous BUILD="" JOBS=1 EPISODES=60000 TRAIN=1 EVAL=1
while (($#)); do
  case "$1" in
    --out) OUT=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --episodes) EPISODES=$2; shift 2 ;;
    --train_only) EVAL=0; shift ;;
    --eval_only) TRAIN=0; shift ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "continuous-actions: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
source scripts/lib/runs.sh
require_positive_ints continuous-actions JOBS EPISODES
require_build continuous-actions
mkdir -p "$OUT/runs"
OUT=$(cd "$OUT" && pwd)
cells=()
for s in 201 202 203; do cells+=("DISCRETE $s" "CONTINUOUS $s"); done
run_dir() { echo "$OUT/runs/simple_spread/MADDPG_${1}_seed$2"; }
total=${#cells[@]}
train_one() {  # k space seed
  local dir
  dir=$(run_dir "$2" "$3")
  [[ -f "$dir/DONE" ]] && return 0
  echo "continuous-actions: [$1/$total] start ${dir#"$OUT"/} $(date -u +%H:%M:%S)"
  if train_run "$dir" "$EPISODES" "env.scenario=simple_spread,env.action_space=$2,algorithm.agents=MADDPG,algorithm.adversaries=MADDPG,env.reward_uncertainty.lambda=0,seed=$3"; then
    echo "continuous-actions: [$1/$total] trained ${dir#"$OUT"/} in $(cat "$dir/DONE") s"
  else
    echo "continuous-actions: FAILED ${dir#"$OUT"/}; see its train.log" >&2
    return 1
  fi
}
if ((TRAIN)); then
  echo "continuous-actions: $total runs into $OUT, $JOBS at a time, binaries $BUILD"
  run_cells "$JOBS" train_one "${cells[@]}" || { echo "continuous-actions: some runs failed" >&2; exit 1; }
fi
((EVAL)) || exit 0
for c in "${cells[@]}"; do
  read -r space s <<< "$c"
  run=$(run_dir "$space" "$s")
  [[ -f $run/DONE ]] || continue
  eval_json "$OUT/eval/simple_spread/$space/s$s.json" "$run" "$run" 0 1000 continuous-actions
done
python3 scripts/continuous_report.py "$OUT"
