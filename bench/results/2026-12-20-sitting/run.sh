#!/bin/bash
# Issue 18's fifth sitting, on a quiet machine (nothing else running, nothing built): every
# figure of the issue side by side, after the critic and actor steps went autograd-free
# (models/dense.h). Builds: build/ (main: jemalloc, task-graph rounds, rmarl-learner
# --host_replay, the autograd-free steps) and build-sys/ (built from 0ca17b4, before the
# autograd-free steps, -DRMARL_MALLOC=system, run with learner.parallel_agents=false:
# "before", the code path when issue 18 was filed). e2e_bench's trainer is measured over
# episodes 5,000-16,000 (the window matching the cluster's; 2,000-4,000 as early_env_steps_per_s).
#   1. e2e_bench, 2 actors, 6 alternating rounds: before (separate replay server), on (build/,
#      separate replay server), hosted (build/, --host_replay, then rmarl-train at 1 and 64
#      envs); the before and on runs in rounds 1-4 only;
#   2. learner_bench, both builds;
#   3. the PyTorch ratio, interleaved 5 times (the PyTorch round with its default allocator and
#      with jemalloc preloaded; learner_bench's 1-thread MADDPG round, both builds);
#   4. time to quality: MADDPG lambda 0, seeds 1-3, 40k episodes, one run at a time, before and
#      with build/'s defaults.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-20-sitting
JE=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2
for round in 1 2 3 4 5 6; do
  VARIANTS=("host build true --host_replay")
  ((round <= 4)) && VARIANTS=("before build-sys false --no_trainer" "on build true --no_trainer" "${VARIANTS[@]}")
  for v in "${VARIANTS[@]}"; do
    set -- $v
    echo "$(date +%T) e2e round $round $1"
    BUILD_DIR=$2 bash bench/e2e_bench.sh --actors "2" --warmup_s 10 --window_s 30 \
      --set learner.parallel_agents=$3 $4 --json_out $OUT/e2e_$1_$round.json > $OUT/e2e_$1_$round.txt 2>&1
  done
done
for b in build build-sys; do
  echo "$(date +%T) learner_bench $b"
  $b/bench/learner_bench --rounds=50 --reps=5 --json_out=$OUT/learner_bench_$b.json \
    > /dev/null 2> $OUT/learner_bench_$b.txt
done
for r in 1 2 3 4 5; do
  echo "$(date +%T) ratio $r"
  /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/ratio_pytorch_$r.txt 2>&1
  LD_PRELOAD=$JE /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/ratio_pytorch_jemalloc_$r.txt 2>&1
  for b in build build-sys; do
    $b/bench/learner_bench --scenario=simple_spread --algorithm=maddpg --sections=seq1 \
      --rounds=50 --reps=5 > $OUT/ratio_${b}_$r.json 2>/dev/null
  done
done
echo "$(date +%T) time to quality, before"
BUILD_DIR=build-sys JOBS=1 ONLY=maddpg_lambda0 SET=learner.parallel_agents=false \
  bash bench/learn_spread.sh runs/ttq5_before 40000 > $OUT/ttq_before.txt 2>&1
cp runs/ttq5_before/summary.csv $OUT/ttq_before_summary.csv
echo "$(date +%T) time to quality, after"
BUILD_DIR=build JOBS=1 ONLY=maddpg_lambda0 bash bench/learn_spread.sh runs/ttq5_after 40000 \
  > $OUT/ttq_after.txt 2>&1
cp runs/ttq5_after/summary.csv $OUT/ttq_after_summary.csv
echo "$(date +%T) done"
