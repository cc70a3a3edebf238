#!/usr/bin/env bash
# Learning equivalence of learner.parallel_agents (issue 18): MADDPG and R-MADDPG on
# simple_spread at lambda 0 and 2, seeds 1 2 3, with agent-parallel updates off and on.
# Each run is rmarl-train on deploy/configs/simple_spread.textproto; bench/learn_equivalence.py
# then compares the final returns (95% CIs over the seeds) and plots the curves.
#
#   bench/learn_equivalence.sh [--out DIR] [--episodes 60000] [--seeds "1 2 3"]
#       [--modes "off on"] [--jobs J] [--report_only]
#
# Resumable: a finished run (its DONE file) is skipped; rerun with the same --out. Runs in
# mode "on" use 2 update threads each (learner.threads=2), so --jobs 1 keeps them apart on a
# 2-core machine; "off" runs use one core each. BUILD_DIR picks the binaries (default build).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=runs/learn_equivalence EPISODES=60000 SEEDS="1 2 3" MODES="off on" JOBS=1 TRAIN=1
while (($#)); do
  case "$1" in
    --out) OUT=$2; shift 2 ;;
    --episodes) EPISODES=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --modes) MODES=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --report_only) TRAIN=0; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "learn_equivalence: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
source scripts/lib/runs.sh
require_positive_ints learn_equivalence EPISODES JOBS
for m in $MODES; do
  [[ $m == off || $m == on ]] || { echo "learn_equivalence: --modes: '$m' is neither off nor on" >&2; exit 2; }
done
BUILD=${BUILD_DIR:-build}
ensure_built
mkdir -p "$OUT"

mode_set() {  # off: the default (sequential, reference order); on: 2 agent threads.
  [[ $1 == on ]] && echo ",learner.parallel_agents=true,learner.threads=2" || true
}
cells=()
for m in $MODES; do for algo in MADDPG RMADDPG; do for l in 0 2; do for s in $SEEDS; do
  cells+=("$m $algo $l $s")
done; done; done; done

train_one() {  # index mode algo lambda seed: trains one run unless its DONE file exists
  local k=$1 m=$2 algo=$3 l=$4 s=$5 start=$SECONDS
  local name="${algo,,}_lambda${l}_seed${s}_$m"
  local dir="$OUT/$name"
  [[ -f "$dir/DONE" ]] && return 0
  mkdir -p "$dir"
  if "$BUILD/learner/rmarl-train" --config=deploy/configs/simple_spread.textproto \
      --set="seed=$s,env.reward_uncertainty.lambda=$l,algorithm.agents=$algo,algorithm.adversaries=$algo,checkpoint.dir=$dir$(mode_set "$m")" \
      --episodes="$EPISODES" --log_every=1000 --checkpoint_every="$EPISODES" --run_dir="$dir" \
      2> "$dir/train.log" && grep -q "done: $EPISODES episodes," "$dir/train.log"; then
    echo "$((SECONDS - start))" > "$dir/DONE"
    echo "learn_equivalence: [$k/${#cells[@]}] $name in $(cat "$dir/DONE") s"
  else
    echo "learn_equivalence: FAILED $name; see $dir/train.log" >&2
    return 1
  fi
}
if ((TRAIN)); then
  echo "learn_equivalence: ${#cells[@]} runs of $EPISODES episodes into $OUT, $JOBS at a time"
  run_cells "$JOBS" train_one "${cells[@]}" || { echo "learn_equivalence: some runs failed" >&2; exit 1; }
fi
python3 bench/learn_equivalence.py --out "$OUT" --seeds "$SEEDS"
