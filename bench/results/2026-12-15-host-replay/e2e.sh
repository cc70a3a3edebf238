#!/bin/bash
# The sitting's e2e rounds, after run.sh's other parts, with e2e_bench reading the window's
# status from the learner's /api/status (rmarlctl, which loads LibTorch, took ~0.8 s of CPU
# inside each window; the first pass with it is in rmarlctl-reads/, rounds 5-8 by
# more_e2e.sh). 2 actors, 4 alternating rounds: before (build-sys/, sequential rounds,
# separate replay server), on (build/, separate replay server), host (build/,
# --host_replay), then rmarl-train at 1 and 64 envs.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-host-replay
for round in 1 2 3 4; do
  for v in "before build-sys false --no_trainer" "on build true --no_trainer" "host build true --host_replay"; do
    set -- $v
    echo "$(date +%T) e2e round $round $1"
    BUILD_DIR=$2 bash bench/e2e_bench.sh --actors "2" --warmup_s 10 --window_s 30 \
      --set learner.parallel_agents=$3 $4 --json_out $OUT/e2e_$1_$round.json > $OUT/e2e_$1_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
