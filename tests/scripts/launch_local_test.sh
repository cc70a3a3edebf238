#!/usr/bin/env bash
# The README's main command on a tiny budget: scripts/launch-local.sh must start the cluster,
# print status, train to the end of the run, stop everything and leave logs and checkpoints;
# a bad argument must fail with a message. Bounded by `timeout`.
set -euo pipefail
cd "$(dirname "$0")/../.."
RUN=$(mktemp -d /tmp/rmarl_launch_test.XXXXXX)
trap 'rm -rf "$RUN"' EXIT
fail() { echo "launch_local_test: $*" >&2; echo "--- output" >&2; cat "$RUN/out.txt" >&2 || true; exit 1; }

set +e
timeout 240 scripts/launch-local.sh --run_dir "$RUN/run" --actors 2 --envs 16 --status_every 1 \
  --set learner.max_env_steps=40000,replay.capacity=50000 >"$RUN/out.txt" 2>&1
code=$?
set -e
[[ $code -eq 0 ]] || fail "exit code $code, expected 0"
grep -q "launch-local: replay 127.0.0.1:" "$RUN/out.txt" || fail "no start line"
grep -q "^updates " "$RUN/out.txt" || fail "no status table printed"
grep -q "finished at" "$RUN/run/learner.log" || fail "the learner did not finish the run"
for f in replay.log learner.log actor-1.log actor-2.log learner/algorithm.ckpt \
         learner/learner_state.pb learner/config.textproto checkpoints/replay/replay.ckpt; do
  [[ -s "$RUN/run/$f" ]] || fail "missing $f in the run directory"
done
grep -q "transitions) acked" "$RUN/run/actor-1.log" || fail "actor 1 did not exit cleanly"
# The learner's curve: metrics.csv and a TensorBoard event file with the same scalars.
python3 tests/scripts/tfevents_reader.py "$RUN/run/learner" || fail "learner event file"
# Secure by default: mutual TLS and tokens, each actor under the id of its token's name.
grep -q "mutual TLS and per-role tokens on" "$RUN/out.txt" || fail "no security line"
grep -q "mutual TLS .*roles by token" "$RUN/run/replay.log" || fail "the replay server was not secured"
grep -q "mutual TLS .*roles by token" "$RUN/run/learner.log" || fail "the learner was not secured"
tokens=0
for t in "$RUN/run/credentials/"*.token; do
  secret=$(cut -d. -f3 < "$t")
  [[ ${#secret} -ge 32 ]] || fail "$t holds no secret"
  tokens=$((tokens + 1))
  # No log, status output, config or checkpoint of the run holds a token.
  leaked=$(grep -rlF "$secret" "$RUN/out.txt" "$RUN/run" | grep -v "/credentials/" || true)
  [[ -z $leaked ]] || fail "the token of $(basename "$t") appears in: $leaked"
done
((tokens >= 4)) || fail "expected tokens for 2 actors, the learner and admin, found $tokens"
if pgrep -f "$RUN/run" >/dev/null; then fail "processes of the run are still alive"; fi

set +e
scripts/launch-local.sh --actors zero >"$RUN/bad.txt" 2>&1
code=$?
set -e
[[ $code -eq 2 ]] || fail "--actors zero: exit $code, expected 2"
grep -q -- "--actors must be a positive integer" "$RUN/bad.txt" || fail "--actors zero: no clear message"
echo "launch_local_test: OK"
