#!/bin/bash
# After run.sh: five more interleaved PyTorch-ratio runs (ratio_*_6 .. ratio_*_10), the same
# commands as run.sh's step 3, because its five runs put the ratio's median at 2.96 with a
# 2.22-3.57 spread. run.sh's five runs stay the sitting's figure; these only tell how noisy it is.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-19-sitting
JE=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2
for r in 6 7 8 9 10; do
  echo "$(date +%T) ratio $r"
  /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/ratio_pytorch_$r.txt 2>&1
  LD_PRELOAD=$JE /usr/bin/python3 bench/pytorch_round.py --threads 1 > $OUT/ratio_pytorch_jemalloc_$r.txt 2>&1
  for b in build build-sys; do
    $b/bench/learner_bench --scenario=simple_spread --algorithm=maddpg --sections=seq1 \
      --rounds=50 --reps=5 > $OUT/ratio_${b}_$r.json 2>/dev/null
  done
done
echo "$(date +%T) done"
