#!/bin/bash
# Issue 15's cost: the cluster with HTTP served and one scrape per second of the learner's
# /metrics, its /api/status and the replay's /metrics, against the same cluster without,
# alternating, 2 rounds, 1 actor, nothing else running.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-observability
for round in 1 2; do
  for mode in plain scrape; do
    echo "$(date +%T) round $round $mode"
    flag=""; [[ $mode == scrape ]] && flag="--scrape"
    bash bench/e2e_bench.sh --actors "1" --warmup_s 10 --window_s 30 --no_trainer $flag \
      --json_out $OUT/e2e_${mode}_$round.json > $OUT/e2e_${mode}_$round.txt 2>&1
  done
done
echo "$(date +%T) done"
