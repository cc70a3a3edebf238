#!/usr/bin/env bash
# The main job: a local cluster on loopback — replay server, learner and N actors as separate
# processes — training on the embedded default config (simple_spread, R-MADDPG for both
# teams, lambda = 1, the reference schedule, 60,000 episodes) or on --config FILE.
#
#   scripts/launch-local.sh [--config FILE] [--actors N] [--envs K] [--run_dir DIR]
#                           [--set field.path=value,...] [--status_every S] [--insecure]
#                           [--actor_metrics] [--host_replay] [--python_env=MODULE:FUNCTION]
#
# Mutual TLS and per-role tokens are on by default: scripts/make-certs.sh writes a CA,
# certificates and one token per process into RUN_DIR/credentials (kept on resume), and every
# process gets only its own. --insecure runs plaintext without tokens (loopback only).
#
# Installs and builds what is missing (scripts/setup.sh), writes every log and checkpoint to
# the run directory (default runs/local-<UTC time>), prints `rmarlctl status` every S seconds
# (default 10), and stops everything cleanly on Ctrl-C / SIGTERM (actors flush, the learner
# and the replay server checkpoint) or when the learner finishes. The learner's dashboard and
# the servers' Prometheus /metrics are on loopback ports; --actor_metrics serves each actor's
# /metrics too (the actors then get the token digests, to check the admin role). Run it again with the same
# --run_dir to resume from the checkpoints.
#
# --host_replay: the learner hosts the replay server in its own process (rmarl-learner
# --host_replay) and draws rounds from its table, with no Sample RPC: on one machine the
# cheapest layout (bench/RESULTS.md). Its log lines go to learner.log. The price: the replay's
# contents live and die with the learner process (its checkpoints still hold them).
#
# --python_env=MODULE:FUNCTION: train a game written in Python (PettingZoo's Parallel API;
# FUNCTION() builds one, MODULE is imported from the current directory or PYTHONPATH). Its
# spaces give the config's env.external block (RUN_DIR/config.textproto: --config, then the
# block), the replay server and learner train it from that, and the N actors are Python ones
# (`python3 -m rmarl.launch actor`, rmarl.Actor) with the same credentials.
set -euo pipefail
START_DIR=$PWD
cd "$(dirname "$0")/.."
ROOT=$PWD

CONFIG="" ACTORS="" ENVS="" RUN_DIR="" SET="" STATUS_EVERY=10 SECURE=1 ACTOR_METRICS=0 HOSTED=0
PYENV=""
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
while (($#)); do
  case "$1" in
    --config) CONFIG=$2; shift 2 ;;
    --config=*) CONFIG=${1#*=}; shift ;;
    --actors) ACTORS=$2; shift 2 ;;
    --actors=*) ACTORS=${1#*=}; shift ;;
    --envs) ENVS=$2; shift 2 ;;
    --envs=*) ENVS=${1#*=}; shift ;;
    --run_dir) RUN_DIR=$2; shift 2 ;;
    --run_dir=*) RUN_DIR=${1#*=}; shift ;;
    --set) SET=$2; shift 2 ;;
    --set=*) SET=${1#*=}; shift ;;
    --status_every) STATUS_EVERY=$2; shift 2 ;;
    --status_every=*) STATUS_EVERY=${1#*=}; shift ;;
    --insecure) SECURE=0; shift ;;
    --actor_metrics) ACTOR_METRICS=1; shift ;;
    --host_replay) HOSTED=1; shift ;;
    --python_env) PYENV=${2:-}; shift 2 ;;
    --python_env=*) PYENV=${1#*=}; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "launch-local: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
if [[ -n "$CONFIG" && ! -r "$CONFIG" ]]; then echo "launch-local: --config $CONFIG: not readable" >&2; exit 2; fi
if [[ -n "$ACTORS" && ! "$ACTORS" =~ ^[1-9][0-9]*$ ]]; then echo "launch-local: --actors must be a positive integer, got '$ACTORS'" >&2; exit 2; fi
if [[ -n "$ENVS" && ! "$ENVS" =~ ^[1-9][0-9]*$ ]]; then echo "launch-local: --envs must be a positive integer, got '$ENVS'" >&2; exit 2; fi
if [[ ! "$STATUS_EVERY" =~ ^[1-9][0-9]*$ ]]; then echo "launch-local: --status_every must be a positive integer" >&2; exit 2; fi
if [[ -n "$PYENV" && ! "$PYENV" =~ ^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_]*$ ]]; then
  echo "launch-local: --python_env must be MODULE:FUNCTION, got '$PYENV'" >&2; exit 2
fi

BUILD=${BUILD_DIR:-build}
BINS=("$BUILD/replay/rmarl-replay" "$BUILD/learner/rmarl-learner" "$BUILD/actor/rmarl-actor" "$BUILD/tools/rmarlctl")
need_setup=0
for b in "${BINS[@]}"; do [[ -x "$b" ]] || need_setup=1; done
if ((need_setup)); then scripts/setup.sh; else cmake --build "$BUILD" -j "$(nproc)" >/dev/null; fi

RUN_DIR=${RUN_DIR:-runs/local-$(date -u +%Y%m%dT%H%M%SZ)}
mkdir -p "$RUN_DIR"
RUN_DIR=$(cd "$RUN_DIR" && pwd)
COMMON=()
[[ -n "$CONFIG" ]] && COMMON+=("--config=$(cd "$(dirname "$CONFIG")" && pwd)/$(basename "$CONFIG")")
if [[ -n "$PYENV" ]]; then
  # The game's shape from its spaces, after the --config file (so env.scenario is the game).
  export PYTHONPATH="$(cd "$BUILD" && pwd)/python:$START_DIR${PYTHONPATH:+:$PYTHONPATH}"
  GAME_NAME=$(tr -c 'A-Za-z0-9_\n' '_' <<< "$PYENV")
  { [[ -n "$CONFIG" ]] && cat "$CONFIG"; echo
    /usr/bin/python3 -m rmarl.launch describe "$PYENV" "$GAME_NAME"; } > "$RUN_DIR/config.textproto.tmp" ||
    { echo "launch-local: --python_env $PYENV: could not describe the game" >&2; exit 2; }
  mv "$RUN_DIR/config.textproto.tmp" "$RUN_DIR/config.textproto"
  COMMON=("--config=$RUN_DIR/config.textproto")
  echo "launch-local: $PYENV as the external game '$GAME_NAME' ($RUN_DIR/config.textproto)"
fi
OVERRIDES="checkpoint.dir=$RUN_DIR/checkpoints"
[[ -n "$SET" ]] && OVERRIDES="$OVERRIDES,$SET"
COMMON+=("--set=$OVERRIDES")

# The actor count, before anything starts (the credentials hold one token per actor):
# --actors, else actors.num_actors from --set or the config file, else the default 2.
if [[ -z "$ACTORS" ]]; then
  ACTORS=$(tr ',' '\n' <<< "$SET" | sed -n 's/^actors\.num_actors=\([0-9]*\)$/\1/p' | tail -n1)
  [[ -z "$ACTORS" && -n "$CONFIG" ]] &&
    ACTORS=$(sed -n 's/.*num_actors: *\([0-9]*\).*/\1/p' "$CONFIG" | head -n1)
  ACTORS=${ACTORS:-2}
fi

# Credentials: each process gets its certificate (the CA's for verifying the others) and its
# own token; the servers get the digests of all tokens.
SEC_REPLAY=() SEC_LEARNER=() SEC_ADMIN=()
if ((SECURE)); then
  CRED="$RUN_DIR/credentials"
  scripts/make-certs.sh "$CRED" --actors "$ACTORS" >/dev/null
  SEC_REPLAY=("--tls_cert=$CRED/replay.pem" "--tls_key=$CRED/replay.key" "--tls_ca=$CRED/ca.pem"
              "--tokens_file=$CRED/tokens.txt")
  SEC_LEARNER=("--tls_cert=$CRED/learner.pem" "--tls_key=$CRED/learner.key" "--tls_ca=$CRED/ca.pem"
               "--tokens_file=$CRED/tokens.txt" "--token_file=$CRED/learner.token")
  SEC_ADMIN=("--tls_cert=$CRED/admin.pem" "--tls_key=$CRED/admin.key" "--tls_ca=$CRED/ca.pem"
             "--token_file=$CRED/admin.token")
  echo "launch-local: mutual TLS and per-role tokens on; credentials in $CRED (rmarlctl: ${SEC_ADMIN[*]})"
fi

PIDS=()
REPLAY_PID="" LEARNER_PID=""
stop_all() {
  trap - INT TERM
  echo "launch-local: stopping (actors flush, learner and replay checkpoint)..."
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
  [[ -n "$LEARNER_PID" ]] && { kill -TERM "$LEARNER_PID" 2>/dev/null || true; wait "$LEARNER_PID" 2>/dev/null || true; }
  [[ -n "$REPLAY_PID" ]] && { kill -TERM "$REPLAY_PID" 2>/dev/null || true; wait "$REPLAY_PID" 2>/dev/null || true; }
  echo "launch-local: stopped; logs and checkpoints in $RUN_DIR"
}
trap 'stop_all; exit 130' INT TERM

wait_port() {  # file pid name
  for _ in $(seq 1 600); do
    if [[ -s "$1" ]]; then cat "$1"; return 0; fi
    if ! kill -0 "$2" 2>/dev/null; then
      echo "launch-local: $3 exited at start; its log ($RUN_DIR/$3.log):" >&2
      tail -n 20 "$RUN_DIR/$3.log" >&2
      return 1
    fi
    sleep 0.1
  done
  echo "launch-local: $3 did not start within 60 s" >&2
  return 1
}

rm -f "$RUN_DIR"/*.port
LEARNER_FLAGS=("${COMMON[@]}" ${SEC_LEARNER[@]+"${SEC_LEARNER[@]}"} --listen=127.0.0.1:0
               --port_file="$RUN_DIR/learner.port" --run_dir="$RUN_DIR/learner"
               --http_listen=127.0.0.1:0 --http_port_file="$RUN_DIR/learner.http_port")
if ((HOSTED)); then  # The learner serves the replay's ports and writes its port files.
  "${BINS[1]}" "${LEARNER_FLAGS[@]}" --host_replay=127.0.0.1:0 --replay_port_file="$RUN_DIR/replay.port" \
    --replay_http_listen=127.0.0.1:0 --replay_http_port_file="$RUN_DIR/replay.http_port" 2>"$RUN_DIR/learner.log" &
  LEARNER_PID=$! RPID=$! RNAME=learner
else
  "${BINS[0]}" "${COMMON[@]}" ${SEC_REPLAY[@]+"${SEC_REPLAY[@]}"} --listen=127.0.0.1:0 --port_file="$RUN_DIR/replay.port" \
    --http_listen=127.0.0.1:0 --http_port_file="$RUN_DIR/replay.http_port" 2>"$RUN_DIR/replay.log" &
  REPLAY_PID=$! RPID=$! RNAME=replay
fi
REPLAY_PORT=$(wait_port "$RUN_DIR/replay.port" "$RPID" $RNAME) || { stop_all; exit 1; }
REPLAY="127.0.0.1:$REPLAY_PORT"
REPLAY_METRICS="http://127.0.0.1:$(wait_port "$RUN_DIR/replay.http_port" "$RPID" $RNAME)/metrics" \
  || { stop_all; exit 1; }
if ! ((HOSTED)); then
  "${BINS[1]}" "${LEARNER_FLAGS[@]}" --replay="$REPLAY" 2>"$RUN_DIR/learner.log" &
  LEARNER_PID=$!
fi
LEARNER_PORT=$(wait_port "$RUN_DIR/learner.port" "$LEARNER_PID" learner) || { stop_all; exit 1; }
LEARNER="127.0.0.1:$LEARNER_PORT"
DASHBOARD="http://127.0.0.1:$(wait_port "$RUN_DIR/learner.http_port" "$LEARNER_PID" learner)/" \
  || { stop_all; exit 1; }

for i in $(seq 1 "$ACTORS"); do
  ARGS=("${COMMON[@]}" --replay="$REPLAY" --learner="$LEARNER")
  if ((SECURE)); then  # The id follows from the token's name (actor-i).
    ARGS+=("--tls_cert=$CRED/actor-$i.pem" "--tls_key=$CRED/actor-$i.key" "--tls_ca=$CRED/ca.pem"
           "--token_file=$CRED/actor-$i.token")
  else
    ARGS+=("--actor_id=$i")
  fi
  [[ -n "$ENVS" ]] && ARGS+=("--envs=$ENVS")
  if ((ACTOR_METRICS)); then
    ARGS+=("--http_listen=127.0.0.1:0" "--http_port_file=$RUN_DIR/actor-$i.http_port")
    ((SECURE)) && ARGS+=("--tokens_file=$CRED/tokens.txt")
  fi
  rm -f "$RUN_DIR/actor-$i.http_port"
  if [[ -n "$PYENV" ]]; then  # rmarl.Actor: the same config, credentials through it.
    PYSET=$OVERRIDES
    ((SECURE)) && PYSET+=",security.tls_cert=$CRED/actor-$i.pem,security.tls_key=$CRED/actor-$i.key"
    ((SECURE)) && PYSET+=",security.tls_ca=$CRED/ca.pem,security.token_file=$CRED/actor-$i.token"
    PYARGS=("$PYENV" "--config=$RUN_DIR/config.textproto" "--set=$PYSET" --replay="$REPLAY"
            --learner="$LEARNER")
    ((SECURE)) || PYARGS+=("--actor_id=$i")  # With tokens the id follows from the token.
    [[ -n "$ENVS" ]] && PYARGS+=("--envs=$ENVS")
    /usr/bin/python3 -m rmarl.launch actor "${PYARGS[@]}" 2>"$RUN_DIR/actor-$i.log" &
  else
    "${BINS[2]}" "${ARGS[@]}" 2>"$RUN_DIR/actor-$i.log" &
  fi
  PIDS+=($!)
done
ACTOR_METRICS_URLS=""
if ((ACTOR_METRICS)); then
  for i in $(seq 1 "$ACTORS"); do
    p=$(wait_port "$RUN_DIR/actor-$i.http_port" "${PIDS[$((i - 1))]}" "actor-$i") || { stop_all; exit 1; }
    ACTOR_METRICS_URLS+="${ACTOR_METRICS_URLS:+,}http://127.0.0.1:$p/metrics"
  done
fi
# Run discovery: `rmarlctl status --run_dir=RUN_DIR` (or, from this directory, no flag at all
# for the newest run under runs/) reads the addresses and the read-only monitor credential
# from here (what status, scrapes and the dashboard need; rmarlctl's admin commands take
# the admin files of $CRED as flags).
EP_CRED=""
((SECURE)) && EP_CRED=$CRED
python3 - "$RUN_DIR" "$REPLAY" "$LEARNER" "$EP_CRED" "$DASHBOARD" "$REPLAY_METRICS" \
  "$ACTOR_METRICS_URLS" > "$RUN_DIR/endpoints.json.tmp" <<'PY'
import json, sys
run_dir, replay, learner, cred, dashboard, replay_metrics, actor_metrics = sys.argv[1:8]
e = {"run_dir": run_dir, "replay": replay, "learner": learner, "dashboard": dashboard,
     "replay_metrics": replay_metrics}
if actor_metrics:
    e["actor_metrics"] = actor_metrics.split(",")
if cred:
    e.update(tls_cert=f"{cred}/monitor.pem", tls_key=f"{cred}/monitor.key",
             tls_ca=f"{cred}/ca.pem", token_file=f"{cred}/monitor.token")
print(json.dumps(e, indent=2))
PY
mv "$RUN_DIR/endpoints.json.tmp" "$RUN_DIR/endpoints.json"
if ((HOSTED)); then
  echo "launch-local: replay $REPLAY (hosted by the learner), learner $LEARNER (pid $LEARNER_PID), $ACTORS actors"
else
  echo "launch-local: replay $REPLAY (pid $REPLAY_PID), learner $LEARNER (pid $LEARNER_PID), $ACTORS actors"
fi
echo "launch-local: logs in $RUN_DIR; status: ${BINS[3]} status --run_dir=$RUN_DIR --watch"
TOKEN_NOTE=""
((SECURE)) && TOKEN_NOTE="; the page asks for a token: the read-only one is $CRED/monitor.token"
echo "launch-local: dashboard $DASHBOARD; Prometheus: ${DASHBOARD}metrics, $REPLAY_METRICS$TOKEN_NOTE"

while kill -0 "$LEARNER_PID" 2>/dev/null; do
  for _ in $(seq 1 "$STATUS_EVERY"); do
    kill -0 "$LEARNER_PID" 2>/dev/null || break
    sleep 1
  done
  kill -0 "$LEARNER_PID" 2>/dev/null || break
  # The learner may finish between the check above and the call: an error from a learner
  # that has logged its end (or exited) since is the clean end of the run, not worth a line.
  if table=$("${BINS[3]}" status --run_dir="$RUN_DIR" --timeout_s=3 2>"$RUN_DIR/.status.err"); then
    echo "---- $(date -u +%H:%M:%S)"
    printf '%s\n' "$table"
  elif kill -0 "$LEARNER_PID" 2>/dev/null &&
       ! grep -qE ": (finished|stopped) at [0-9]+ updates" "$RUN_DIR/learner.log"; then
    echo "---- $(date -u +%H:%M:%S)"
    cat "$RUN_DIR/.status.err" >&2
  fi
  if [[ -n "$REPLAY_PID" ]] && ! kill -0 "$REPLAY_PID" 2>/dev/null; then
    echo "launch-local: the replay server exited; see $RUN_DIR/replay.log" >&2
  fi
done
set +e
wait "$LEARNER_PID"; CODE=$?
set -e
LEARNER_PID=""
echo "launch-local: the learner exited with $CODE (see $RUN_DIR/learner.log)"
tail -n 2 "$RUN_DIR/learner.log"
stop_all
exit "$CODE"
