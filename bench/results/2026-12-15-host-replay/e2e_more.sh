#!/bin/bash
# Six more rounds of the contested ratio only, right after e2e.sh (same reads through
# /api/status): the hosted cluster, then rmarl-train at 1 and 64 envs, as rounds 5-10.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-host-replay
for round in 5 6 7 8 9 10; do
  echo "$(date +%T) e2e round $round host"
  bash bench/e2e_bench.sh --actors "2" --warmup_s 10 --window_s 30 --host_replay \
    --json_out $OUT/e2e_host_$round.json > $OUT/e2e_host_$round.txt 2>&1
done
echo "$(date +%T) done"
