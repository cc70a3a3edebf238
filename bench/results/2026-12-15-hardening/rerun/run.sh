#!/bin/bash
# The e2e half of the side by side again (2 rounds, alternating), with nothing else running:
# build-pre (commit 62112cf) against build (after issues 13 and 14), to recheck the
# single-process trainer's 1-env figure. Summarize with
#   bench/side_by_side.py bench/results/2026-12-15-hardening/rerun build-pre build
set -u
cd "$(dirname "$0")/../../../.."
OUT=bench/results/2026-12-15-hardening/rerun
for round in 1 2; do
  for b in build-pre build; do
    echo "$(date +%T) round $round $b e2e"
    BUILD_DIR=$b bash bench/e2e_bench.sh --actors "1 2" --warmup_s 10 --window_s 20 \
      --json_out $OUT/e2e_${b}_$round.json > $OUT/e2e_${b}_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
