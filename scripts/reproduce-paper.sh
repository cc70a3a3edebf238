#!/usr/bin/env bash
# Reproduces the paper's experiments (Zhang et al., Tables 1-3, Figures 1-3): trains the grid
# scenarios x algorithms x lambda x seeds with the single-process trainer (both teams of a run
# use the run's algorithm), then plays every agents-team against every adversaries-team
# (cross-play) at the run's lambda with `rmarlctl eval`, and writes tables (Markdown, CSV),
# plots (PNG, gnuplot) and provenance into the results directory.
#
#   scripts/reproduce-paper.sh [--quick] [--episodes N] [--seeds "1 2 3"]
#       [--scenarios "simple_spread simple_push"] [--lambdas "0 2"]
#       [--algorithms "MADDPG RMADDPG"] [--eval_episodes 1000] [--jobs J] [--out DIR]
#       [--train_only] [--eval_only]
#
# Defaults: the paper's grid (the four scenarios, MADDPG, M3DDPG and R-MADDPG, lambda 0-3,
# 5 seeds, 60,000 episodes: 240 runs, ~8 h on 2 cores), jobs = cores, out = results/<UTC date>.
# results/2026-12-13 was made with --scenarios "simple_spread simple_push" --algorithms
# "MADDPG RMADDPG" --lambdas "0 2" --seeds "1 2 3".
# Resumable: a finished run (its DONE file) is skipped; rerun with the same --out.
# --quick: a tiny budget for CI (300 episodes, 1 seed, cooperative navigation and keep-away,
# MADDPG and R-MADDPG, lambda 0, 20 eval episodes).
set -euo pipefail
cd "$(dirname "$0")/.."
EPISODES=60000 SEEDS="1 2 3 4 5" SCENARIOS="simple_spread simple_push simple_adversary simple_tag"
LAMBDAS="0 1 2 3" ALGORITHMS="MADDPG M3DDPG RMADDPG" EVAL_EPISODES=1000 JOBS=$(nproc) OUT="" TRAIN=1 EVAL=1 QUICK=0
while (($#)); do
  case "$1" in
    --quick) QUICK=1; shift ;;
    --episodes) EPISODES=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --scenarios) SCENARIOS=$2; shift 2 ;;
    --lambdas) LAMBDAS=$2; shift 2 ;;
    --algorithms) ALGORITHMS=$2; shift 2 ;;
    --eval_episodes) EVAL_EPISODES=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --train_only) EVAL=0; shift ;;
    --eval_only) TRAIN=0; shift ;;
    -h|--help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "reproduce-paper: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
if ((QUICK)); then
  EPISODES=300 SEEDS="1" LAMBDAS="0" EVAL_EPISODES=20
  SCENARIOS="simple_spread simple_push" ALGORITHMS="MADDPG RMADDPG"
fi
source scripts/lib/runs.sh
require_positive_ints reproduce-paper EPISODES EVAL_EPISODES JOBS
OUT=${OUT:-results/$(date -u +%Y-%m-%d)}
mkdir -p "$OUT/runs"
OUT=$(cd "$OUT" && pwd)
BUILD=${BUILD_DIR:-build}
ensure_built

run_name() { echo "$1/${2}_lambda${3}_seed${4}"; }  # scenario algo lambda seed
train_one() {  # scenario algo lambda seed
  local dir="$OUT/runs/$(run_name "$@")"
  [[ -f "$dir/DONE" ]] && { echo "reproduce-paper: skip $(run_name "$@") (done)"; return 0; }
  if train_run "$dir" "$EPISODES" \
      "env.scenario=$1,algorithm.agents=$2,algorithm.adversaries=$2,env.reward_uncertainty.lambda=$3,seed=$4"; then
    echo "reproduce-paper: trained $(run_name "$@") in $(cat "$dir/DONE") s"
  else
    echo "reproduce-paper: FAILED $(run_name "$@"); see $dir/train.log" >&2
    return 1
  fi
}

if ((TRAIN)); then
  echo "reproduce-paper: training into $OUT/runs, $JOBS at a time"
  pids=() failed=0
  for sc in $SCENARIOS; do for algo in $ALGORITHMS; do for l in $LAMBDAS; do for s in $SEEDS; do
    while (( $(jobs -rp | wc -l) >= JOBS )); do wait -n || failed=1; done
    train_one "$sc" "$algo" "$l" "$s" &
  done; done; done; done
  while (( $(jobs -rp | wc -l) > 0 )); do wait -n || failed=1; done
  ((failed)) && { echo "reproduce-paper: some runs failed" >&2; exit 1; }
fi
((EVAL)) || exit 0
exec scripts/paper-tables.sh --out "$OUT" --scenarios "$SCENARIOS" --algorithms "$ALGORITHMS" \
  --lambdas "$LAMBDAS" --seeds "$SEEDS" --eval_episodes "$EVAL_EPISODES" --episodes "$EPISODES"
