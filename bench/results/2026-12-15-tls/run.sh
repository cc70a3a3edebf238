#!/bin/bash
# TLS against plaintext (issue 14), with nothing else running. replay_bench measures both in
# one process, alternating rep by rep (credentials from scripts/make-certs.sh); e2e_bench runs
# the cluster plaintext and with mutual TLS + per-actor tokens, alternating, 2 rounds.
set -u
cd "$(dirname "$0")/../../.."
OUT=bench/results/2026-12-15-tls
CRED=$(mktemp -d /tmp/rmarl_tls_bench.XXXXXX)
scripts/make-certs.sh "$CRED" --actors 2 >/dev/null
echo "$(date +%T) replay_bench"
build/bench/replay_bench --reps=3 --credentials="$CRED" --json_out=$OUT/replay_tls.json \
  > $OUT/replay_tls.txt 2>&1
for round in 1 2; do
  for mode in plain tls; do
    echo "$(date +%T) round $round e2e $mode"
    flag=""; [[ $mode == tls ]] && flag="--tls"
    bash bench/e2e_bench.sh --actors "1 2" --warmup_s 10 --window_s 20 --no_trainer $flag \
      --json_out $OUT/e2e_${mode}_$round.json > $OUT/e2e_${mode}_$round.txt 2>&1
  done
done
rm -rf "$CRED"
echo "$(date +%T) done"
