#!/bin/bash
# Side-by-side: pre-refactor (build-pre) vs now (build), alternating, 3 rounds.
cd /work/main
for round in 1 2 3; do
  for b in build-pre build; do
    tag=$(basename $b)
    echo "$(date +%T) round $round $tag env" 
    $b/bench/env_bench --steps=1000000 --reps=5 --json_out=/tmp/sbs/env_${tag}_$round.json > /tmp/sbs/env_${tag}_$round.txt 2>&1
    echo "$(date +%T) round $round $tag replay"
    $b/bench/replay_bench --reps=3 --json_out=/tmp/sbs/replay_${tag}_$round.json > /tmp/sbs/replay_${tag}_$round.txt 2>&1
    echo "$(date +%T) round $round $tag learner"
    $b/bench/learner_bench --rounds=50 --reps=5 --json_out=/tmp/sbs/learner_${tag}_$round.json > /tmp/sbs/learner_${tag}_$round.txt 2>&1
  done
done
for round in 1 2; do
  for b in build-pre build; do
    tag=$(basename $b)
    echo "$(date +%T) round $round $tag e2e"
    BUILD_DIR=$b bash bench/e2e_bench.sh --actors "1 2" --warmup_s 10 --window_s 20 --json_out /tmp/sbs/e2e_${tag}_$round.json > /tmp/sbs/e2e_${tag}_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
