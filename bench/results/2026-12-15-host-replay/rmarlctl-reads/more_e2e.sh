#!/bin/bash
# Four more e2e rounds right after run.sh (same quiet machine): the separate-replay cluster and
# the hosted one with the trainer beside, as rounds 5-8.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-host-replay
for round in 5 6 7 8; do
  for v in "on build true --no_trainer" "host build true --host_replay"; do
    set -- $v
    echo "$(date +%T) e2e round $round $1"
    BUILD_DIR=$2 bash bench/e2e_bench.sh --actors "2" --warmup_s 10 --window_s 30 \
      --set learner.parallel_agents=$3 $4 --json_out $OUT/e2e_$1_$round.json > $OUT/e2e_$1_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
