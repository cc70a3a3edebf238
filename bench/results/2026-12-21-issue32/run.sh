#!/usr/bin/env bash
# Issue 32's TLS figure: the whole cluster (bench/e2e_bench.sh, 1 and 2 actors) with mutual
# TLS and per-actor tokens against plaintext, alternating round by round (3 rounds), the
# training grid SIGSTOPped for the sitting. Writes e2e_{plain,tls}_<round>.json here.
set -euo pipefail
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-21-issue32
PIDS=$(pgrep -f rmarl-train || true)
[[ -n $PIDS ]] && kill -STOP $PIDS
trap '[[ -n "$PIDS" ]] && kill -CONT $PIDS' EXIT
for r in 1 2 3; do
  bench/e2e_bench.sh --actors "1 2" --no_trainer --warmup_s 10 --window_s 30 \
    > "$OUT/e2e_plain_$r.json" 2> "$OUT/e2e_plain_$r.txt"
  bench/e2e_bench.sh --actors "1 2" --no_trainer --warmup_s 10 --window_s 30 --tls \
    > "$OUT/e2e_tls_$r.json" 2> "$OUT/e2e_tls_$r.txt"
done
