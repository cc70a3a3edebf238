#!/bin/bash
# Side by side, alternating, in one sitting with nothing else running: build-pre (commit
# 62112cf, before the layering refactor and the hardening) and build (after issue 13).
# 5 rounds of replay_bench --reps=3, then 3 rounds of e2e_bench (1 and 2 actors, the trainer
# with 1 and 64 envs). Summarize with bench/side_by_side.py DIR build-pre build.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-hardening
for round in 1 2 3 4 5; do
  for b in build-pre build; do
    echo "$(date +%T) round $round $b replay"
    $b/bench/replay_bench --reps=3 --json_out=$OUT/replay_${b}_$round.json > $OUT/replay_${b}_$round.txt 2>&1
  done
done
for round in 1 2 3; do
  for b in build-pre build; do
    echo "$(date +%T) round $round $b e2e"
    BUILD_DIR=$b bash bench/e2e_bench.sh --actors "1 2" --warmup_s 10 --window_s 20 \
      --json_out $OUT/e2e_${b}_$round.json > $OUT/e2e_${b}_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
