#!/bin/bash
# Issue 18's second sitting, on a quiet machine (nothing else running, nothing built), with two
# builds of the same source: build/ (jemalloc, the default) and build-sys/ (-DRMARL_MALLOC=system,
# glibc's malloc). "Before" = build-sys/ with learner.parallel_agents=false: the sequential round
# and glibc's allocator, what the cluster and rmarl-train ran when issue 18 was filed (the
# sequential path is unchanged since: a 3,000-episode run gives identical metrics).
#   1. learner_bench, both builds;
#   2. the same-machine PyTorch round, 3 times with its default allocator and 3 with jemalloc;
#   3. e2e_bench, 2 actors and the trainer beside: before, build-sys parallel on, build parallel
#      off, build parallel on (the default), 2 rounds alternating;
#   4. time to quality: MADDPG lambda 0, seeds 1-3, 40k episodes, one run at a time, before and
#      with build/'s defaults (parallel rounds on).
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-allocator
for b in build build-sys; do
  echo "$(date +%T) learner_bench $b"
  $b/bench/learner_bench --rounds=50 --reps=5 --json_out=$OUT/learner_bench_$b.json \
    > /dev/null 2> $OUT/learner_bench_$b.txt
done
JE=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2
for r in 1 2 3; do
  echo "$(date +%T) pytorch_round $r"
  /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/pytorch_round_$r.txt 2>&1
  LD_PRELOAD=$JE /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/pytorch_round_jemalloc_$r.txt 2>&1
done
for round in 1 2; do
  for v in "before build-sys false" "sys_on build-sys true" "off build false" "on build true"; do
    set -- $v
    echo "$(date +%T) e2e round $round $1"
    BUILD_DIR=$2 bash bench/e2e_bench.sh --actors "2" --warmup_s 10 --window_s 30 \
      --set learner.parallel_agents=$3 --json_out $OUT/e2e_$1_$round.json > $OUT/e2e_$1_$round.txt 2>&1
  done
done
echo "$(date +%T) time to quality, before"
BUILD_DIR=build-sys JOBS=1 ONLY=maddpg_lambda0 SET=learner.parallel_agents=false \
  bash bench/learn_spread.sh runs/ttq_before 40000 > $OUT/ttq_before.txt 2>&1
cp runs/ttq_before/summary.csv $OUT/ttq_before_summary.csv
echo "$(date +%T) time to quality, after"
BUILD_DIR=build JOBS=1 ONLY=maddpg_lambda0 bash bench/learn_spread.sh runs/ttq_after 40000 \
  > $OUT/ttq_after.txt 2>&1
cp runs/ttq_after/summary.csv $OUT/ttq_after_summary.csv
echo "$(date +%T) done"
