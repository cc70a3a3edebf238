#!/bin/bash
# The replay half of the side by side again (3 rounds, alternating), with nothing else
# running: build-pre (commit 62112cf) against build (after issues 13 and 14, plaintext).
set -u
cd "$(dirname "$0")/../../../.."
OUT=bench/results/2026-12-15-hardening/rerun
for round in 1 2 3; do
  for b in build-pre build; do
    echo "$(date +%T) round $round $b replay"
    $b/bench/replay_bench --reps=3 --json_out=$OUT/replay_${b}_$round.json > $OUT/replay_${b}_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
