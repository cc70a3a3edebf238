#!/bin/bash
# Issue 18's sitting, on a quiet machine (training runs paused with SIGSTOP, nothing built):
# learner_bench (sequential rounds at 1 and 2 LibTorch threads, parallel rounds on 1, 2 and N
# agent threads), the same-machine PyTorch round 3 times, then e2e_bench with 2 actors and
# the trainer beside it, parallel rounds off and on alternating, 2 rounds.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-parallel
B=${BUILD_DIR:-build}
echo "$(date +%T) learner_bench"
$B/bench/learner_bench --rounds=50 --reps=5 --json_out=$OUT/learner_bench.json \
  > /dev/null 2> $OUT/learner_bench.txt
for r in 1 2 3; do
  echo "$(date +%T) pytorch_round $r"
  /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/pytorch_round_$r.txt 2>&1
done
for round in 1 2; do
  for mode in off on; do
    echo "$(date +%T) e2e round $round parallel $mode"
    flag=false; [[ $mode == on ]] && flag=true
    BUILD_DIR=$B bash bench/e2e_bench.sh --actors "2" --warmup_s 10 --window_s 30 \
      --set learner.parallel_agents=$flag \
      --json_out $OUT/e2e_${mode}_$round.json > $OUT/e2e_${mode}_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
