#!/usr/bin/env bash
# The README's main command on a tiny budget: scripts/launch-local.sh must start the cluster,
# print status, train to the end of the run, stop everything and leave logs and checkpoints;
# a bad argument must fail with a message. Bounded by `timeout`.
#   launch_local_test.sh [--host_replay]
# --host_replay: the same with the replay server hosted by the learner (its lines in
# learner.log, no replay process).
set -euo pipefail
HOSTED=()
[[ ${1:-} == --host_replay ]] && HOSTED=(--host_replay)
cd "$(dirname "$0")/../.."
RUN=$(mktemp -d /tmp/rmarl_launch_test.XXXXXX)
LAUNCH=""
# On any exit: stop a launch still running (it stops its cluster on TERM), then clean up.
trap '[[ -n "$LAUNCH" ]] && kill -TERM "$LAUNCH" 2>/dev/null && wait "$LAUNCH" 2>/dev/null; rm -rf "$RUN"' EXIT
fail() { echo "launch_local_test: $*" >&2; echo "--- output" >&2; cat "$RUN/out.txt" >&2 || true; exit 1; }

CTL=$(cd "${BUILD_DIR:-build}" && pwd)/tools/rmarlctl
# The run lives in $RUN/runs/ so that rmarlctl, started in $RUN with no address, finds it.
# 150k env steps: long enough (~15 s at ~10k steps/s) that the status calls below find it
# still training; 40k steps ended in 4 s once the learner got faster.
timeout 240 scripts/launch-local.sh ${HOSTED[@]+"${HOSTED[@]}"} --run_dir "$RUN/runs/tiny" --actors 2 --envs 16 --status_every 1 \
  --set learner.max_env_steps=150000,replay.capacity=50000 >"$RUN/out.txt" 2>&1 &
LAUNCH=$!
for _ in $(seq 1 1200); do [[ -s "$RUN/runs/tiny/endpoints.json" ]] && break; sleep 0.1; done
[[ -s "$RUN/runs/tiny/endpoints.json" ]] || fail "no endpoints.json within 120 s"
# Run discovery, while it trains: by --run_dir, and with no flag at all from the parent.
"$CTL" status --run_dir="$RUN/runs/tiny" >"$RUN/found.txt" 2>&1 || fail "status --run_dir: $(cat "$RUN/found.txt")"
grep -q "^updates " "$RUN/found.txt" || fail "status --run_dir printed no table"
(cd "$RUN" && "$CTL" status --json) >"$RUN/newest.txt" 2>"$RUN/newest.err" \
  || fail "status with no address: $(cat "$RUN/newest.err")"
grep -q "the newest run, runs/tiny/endpoints.json" "$RUN/newest.err" || fail "no discovery line"
python3 -c 'import json,sys; json.loads(open(sys.argv[1]).readline())["status"]["run_id"]' "$RUN/newest.txt" \
  || fail "status --json of the discovered run"
set +e
wait "$LAUNCH"
code=$?
LAUNCH=""
set -e
[[ $code -eq 0 ]] || fail "exit code $code, expected 0"
# A clean end prints no error line (the status printer does not race the shutdown).
if grep -q "did not answer" "$RUN/out.txt"; then fail "an error line at a clean shutdown"; fi
grep -q "launch-local: replay 127.0.0.1:" "$RUN/out.txt" || fail "no start line"
grep -q "^updates " "$RUN/out.txt" || fail "no status table printed"
grep -q "finished at" "$RUN/runs/tiny/learner.log" || fail "the learner did not finish the run"
REPLAY_LOG=replay.log
if ((${#HOSTED[@]})); then
  REPLAY_LOG=learner.log
  grep -q "replay server hosted in this process" "$RUN/runs/tiny/learner.log" || fail "the replay was not hosted"
  grep -q "(hosted by the learner)" "$RUN/out.txt" || fail "no hosted start line"
  [[ ! -e "$RUN/runs/tiny/replay.log" ]] || fail "a replay process ran"
  # Shut down after the learner: its final checkpoint holds every transition inserted.
  grep -q "\[replay\] .*checkpoint: .* transitions" "$RUN/runs/tiny/learner.log" || fail "no final replay checkpoint"
fi
for f in $REPLAY_LOG learner.log actor-1.log actor-2.log learner/algorithm.ckpt learner/policy.rmpol \
         learner/learner_state.pb learner/config.textproto checkpoints/replay/replay.ckpt; do
  [[ -s "$RUN/runs/tiny/$f" ]] || fail "missing $f in the run directory"
done
grep -q "transitions) acked" "$RUN/runs/tiny/actor-1.log" || fail "actor 1 did not exit cleanly"
# The learner's curve: metrics.csv and a TensorBoard event file with the same scalars.
python3 tests/scripts/tfevents_reader.py "$RUN/runs/tiny/learner" || fail "learner event file"
# Secure by default: mutual TLS and tokens, each actor under the id of its token's name.
grep -q "mutual TLS and per-role tokens on" "$RUN/out.txt" || fail "no security line"
grep -q "\[replay\] .*mutual TLS .*roles by token" "$RUN/runs/tiny/$REPLAY_LOG" || fail "the replay server was not secured"
grep -q "mutual TLS .*roles by token" "$RUN/runs/tiny/learner.log" || fail "the learner was not secured"
tokens=0
for t in "$RUN/runs/tiny/credentials/"*.token; do
  secret=$(cut -d. -f3 < "$t")
  [[ ${#secret} -ge 32 ]] || fail "$t holds no secret"
  tokens=$((tokens + 1))
  # No log, status output, config or checkpoint of the run holds a token.
  leaked=$(grep -rlF "$secret" "$RUN/out.txt" "$RUN/runs/tiny" | grep -v "/credentials/" || true)
  [[ -z $leaked ]] || fail "the token of $(basename "$t") appears in: $leaked"
done
((tokens >= 4)) || fail "expected tokens for 2 actors, the learner and admin, found $tokens"
if pgrep -f "$RUN/runs/tiny" >/dev/null; then fail "processes of the run are still alive"; fi

set +e
scripts/launch-local.sh --actors zero >"$RUN/bad.txt" 2>&1
code=$?
set -e
[[ $code -eq 2 ]] || fail "--actors zero: exit $code, expected 2"
grep -q -- "--actors must be a positive integer" "$RUN/bad.txt" || fail "--actors zero: no clear message"
echo "launch_local_test: OK"
