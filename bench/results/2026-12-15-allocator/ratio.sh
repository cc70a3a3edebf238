#!/bin/bash
# The PyTorch ratio, interleaved: 5 times in a row, the PyTorch-Python MADDPG round (default
# allocator, then jemalloc preloaded) and learner_bench's sequential 1-thread MADDPG round on
# simple_spread (build/: jemalloc; build-sys/: glibc), so that each ratio is measured within
# one minute of the machine's state.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-allocator
JE=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2
for r in 1 2 3 4 5; do
  /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/ratio_pytorch_$r.txt 2>&1
  LD_PRELOAD=$JE /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/ratio_pytorch_jemalloc_$r.txt 2>&1
  for b in build build-sys; do
    $b/bench/learner_bench --scenario=simple_spread --algorithm=maddpg --sections=seq1 \
      --rounds=50 --reps=5 > $OUT/ratio_${b}_$r.json 2>/dev/null
  done
done
