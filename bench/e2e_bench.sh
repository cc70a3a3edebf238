#!/usr/bin/env bash
# e2e_bench: the whole cluster on this machine (replay server, learner, N actors as processes
# on loopback) at the reference schedule (one update round per 100 env steps), for N = 1, 2, 4:
# env steps/s and updates/s over a steady window after learning starts, and the weight
# broadcast latency (publish -> actor swap) p50/p99 the actors reported. Beside them, the
# single-process trainer (rmarl-train) on the same config, 1 env and 64 envs, in the window of
# its run that matches the cluster's (below).
#
#   bench/e2e_bench.sh [--actors "1 2 4"] [--warmup_s 10] [--window_s 30] [--set a=b,...]
#                      [--json_out FILE] [--tls] [--no_trainer] [--scrape] [--host_replay]
#
# --tls: the cluster with mutual TLS and per-actor tokens (scripts/make-certs.sh), as
# scripts/launch-local.sh runs it. --no_trainer: skip the rmarl-train figures. --scrape: the
# learner and replay serve HTTP (--http_listen) and a scraper reads the learner's /metrics,
# its /api/status and the replay's /metrics once a second through the window (issue 15's cost).
# --host_replay: the learner hosts the replay server in its own process (rmarl-learner
# --host_replay) and draws rounds from its table; the actors insert there, over gRPC as before.
# Default config: the embedded default (simple_spread, R-MADDPG both teams, lambda 1,
# batch 1024, 64 envs per actor). BUILD_DIR (default build) picks the binaries, e.g. a
# pre-change build for side-by-side runs. Table on stderr, JSON on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
ACTORS="1 2 4" WARMUP=10 WINDOW=30 SET="" JSON_OUT="" TLS=0 TRAINER=1 SCRAPE=0 HOSTED=0
while (($#)); do
  case "$1" in
    --actors) ACTORS=$2; shift 2 ;;
    --warmup_s) WARMUP=$2; shift 2 ;;
    --window_s) WINDOW=$2; shift 2 ;;
    --set) SET=$2; shift 2 ;;
    --json_out) JSON_OUT=$2; shift 2 ;;
    --tls) TLS=1; shift ;;
    --no_trainer) TRAINER=0; shift ;;
    --scrape) SCRAPE=1; shift ;;
    --host_replay) HOSTED=1; shift ;;
    *) echo "e2e_bench: unknown argument $1" >&2; exit 2 ;;
  esac
done
B=${BUILD_DIR:-build}
for b in replay/rmarl-replay learner/rmarl-learner actor/rmarl-actor tools/rmarlctl learner/rmarl-train; do
  [[ -x $B/$b ]] || { echo "e2e_bench: $B/$b missing; run scripts/setup.sh" >&2; exit 2; }
done
WORK=$(mktemp -d /tmp/rmarl_e2e.XXXXXX)
PIDS=()
cleanup() { for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap 'cleanup; rm -rf "$WORK"' EXIT

SEC_REPLAY=() SEC_LEARNER=() SEC_ADMIN=()
if ((TLS)); then
  C=$WORK/credentials
  scripts/make-certs.sh "$C" --actors 8 >/dev/null
  SEC_REPLAY=("--tls_cert=$C/replay.pem" "--tls_key=$C/replay.key" "--tls_ca=$C/ca.pem" "--tokens_file=$C/tokens.txt")
  SEC_LEARNER=("--tls_cert=$C/learner.pem" "--tls_key=$C/learner.key" "--tls_ca=$C/ca.pem"
               "--tokens_file=$C/tokens.txt" "--token_file=$C/learner.token")
  SEC_ADMIN=("--tls_cert=$C/admin.pem" "--tls_key=$C/admin.key" "--tls_ca=$C/ca.pem" "--token_file=$C/admin.token")
fi
actor_security() {  # i
  if ((TLS)); then
    echo "--tls_cert=$C/actor-$1.pem --tls_key=$C/actor-$1.key --tls_ca=$C/ca.pem --token_file=$C/actor-$1.token"
  else
    echo "--actor_id=$1"
  fi
}
status_json() { $B/tools/rmarlctl status ${SEC_ADMIN[@]+"${SEC_ADMIN[@]}"} --learner="$1" --json --timeout_s=5; }
# The window's two reads, which must not cost the cluster CPU: rmarlctl loads LibTorch (~0.8 s of
# CPU, inside the window on 2 cores), so plaintext runs read the learner's /api/status (the same
# TrainingStatus, ~50 ms of Python); --tls runs keep rmarlctl.
window_status() {  # learner-address cluster-dir
  if ((TLS)); then status_json "$1"; return; fi
  python3 -c 'import sys, urllib.request; sys.stdout.write(urllib.request.urlopen(sys.argv[1], timeout=5).read().decode())' \
    "http://127.0.0.1:$(cat "$2/lhttp")/api/status"
}
field() {  # json-file python-expression
  python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print($2)" "$1"
}

RESULTS=()
for n in $ACTORS; do
  D=$WORK/cluster$n; mkdir -p "$D"
  OV="--set=checkpoint.dir=$D/ckpt,replay.checkpoint_interval_s=0,learner.checkpoint_every_updates=1000000"
  [[ -n $SET ]] && OV="$OV,$SET"
  PIDS=()
  HTTP_R=() HTTP_L=()
  # The learner's HTTP port also serves the window's status reads when plaintext.
  if ((SCRAPE || !TLS)); then HTTP_L=(--http_listen=127.0.0.1:0 --http_port_file="$D/lhttp"); fi
  if ((SCRAPE)); then HTTP_R=(--http_listen=127.0.0.1:0 --http_port_file="$D/rhttp"); fi
  if ((HOSTED)); then
    HTTP_RH=()
    ((SCRAPE)) && HTTP_RH=(--replay_http_listen=127.0.0.1:0 --replay_http_port_file="$D/rhttp")
    $B/learner/rmarl-learner "$OV" ${SEC_LEARNER[@]+"${SEC_LEARNER[@]}"} \
      ${HTTP_L[@]+"${HTTP_L[@]}"} ${HTTP_RH[@]+"${HTTP_RH[@]}"} --listen=127.0.0.1:0 --port_file="$D/lport" \
      --host_replay=127.0.0.1:0 --replay_port_file="$D/rport" --run_dir="$D/learner" 2>"$D/learner.log" & PIDS+=($!)
    for _ in $(seq 300); do [[ -s $D/lport ]] && break; sleep 0.1; done
    R=127.0.0.1:$(cat "$D/rport")
  else
    $B/replay/rmarl-replay "$OV" ${SEC_REPLAY[@]+"${SEC_REPLAY[@]}"} ${HTTP_R[@]+"${HTTP_R[@]}"} --listen=127.0.0.1:0 --port_file="$D/rport" 2>"$D/replay.log" & PIDS+=($!)
    for _ in $(seq 100); do [[ -s $D/rport ]] && break; sleep 0.1; done
    R=127.0.0.1:$(cat "$D/rport")
    $B/learner/rmarl-learner "$OV" ${SEC_LEARNER[@]+"${SEC_LEARNER[@]}"} ${HTTP_L[@]+"${HTTP_L[@]}"} --listen=127.0.0.1:0 --port_file="$D/lport" --replay="$R" \
      --run_dir="$D/learner" 2>"$D/learner.log" & PIDS+=($!)
    for _ in $(seq 300); do [[ -s $D/lport ]] && break; sleep 0.1; done
  fi
  L=127.0.0.1:$(cat "$D/lport")
  for i in $(seq 1 "$n"); do
    # shellcheck disable=SC2046  # Word splitting of the flag list is intended.
    $B/actor/rmarl-actor "$OV" --replay="$R" --learner="$L" $(actor_security "$i") 2>"$D/actor$i.log" & PIDS+=($!)
  done
  echo "e2e_bench: $n actor(s): waiting for learning to start..." >&2
  for _ in $(seq 600); do
    status_json "$L" > "$D/s.json" 2>/dev/null || true
    [[ -s $D/s.json ]] && (( $(field "$D/s.json" "s['status']['updates']") > 0 )) && break
    sleep 1
  done
  if ((SCRAPE)); then  # One scrape of each endpoint per second, as Prometheus and the page would.
    AUTH=""; ((TLS)) && AUTH="$(cat "$C/admin.token")"
    python3 - "$(cat "$D/lhttp")" "$(cat "$D/rhttp")" "$AUTH" >"$D/scrapes.txt" 2>&1 <<'PY' & PIDS+=($!)
import sys, time, urllib.request
lp, rp, token = sys.argv[1:4]
h = {"Authorization": "Bearer " + token} if token else {}
n = 0
while True:
    t = time.time()
    for u in (f"http://127.0.0.1:{lp}/metrics", f"http://127.0.0.1:{lp}/api/status", f"http://127.0.0.1:{rp}/metrics"):
        urllib.request.urlopen(urllib.request.Request(u, headers=h), timeout=5).read()
    n += 1
    print(n, flush=True)
    time.sleep(max(0.0, 1.0 - (time.time() - t)))
PY
  fi
  sleep "$WARMUP"
  window_status "$L" "$D" > "$D/a.json"; T0=$(date +%s.%N)
  sleep "$WINDOW"
  window_status "$L" "$D" > "$D/b.json"; T1=$(date +%s.%N)
  SCRAPES=0; ((SCRAPE)) && SCRAPES=$(tail -n1 "$D/scrapes.txt" 2>/dev/null | grep -Eo '^[0-9]+$' || echo 0)
  RESULT=$(python3 - "$D/a.json" "$D/b.json" "$T0" "$T1" "$n" "$TLS" "$SCRAPE" "$SCRAPES" "$HOSTED" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))["status"]; b = json.load(open(sys.argv[2]))["status"]
dt = float(sys.argv[4]) - float(sys.argv[3]); n = int(sys.argv[5])
steps = (int(b["env_steps"]) - int(a["env_steps"])) / dt
upd = (int(b["updates"]) - int(a["updates"])) / dt
print(json.dumps({"mode": "cluster", "host_replay": bool(int(sys.argv[9])), "tls": bool(int(sys.argv[6])), "scrape": bool(int(sys.argv[7])),
                  "scrape_rounds": int(sys.argv[8]),
                  "actors": n, "env_steps_per_s": round(steps, 1),
                  "updates_per_s": round(upd, 2),
                  "env_steps_per_update": round(steps / upd, 1) if upd else None,
                  "weight_swap_p50_ms": int(b["weight_swap_latency_p50_us"]) / 1000,
                  "weight_swap_p99_ms": int(b["weight_swap_latency_p99_us"]) / 1000,
                  "weight_swaps": int(b["weight_swaps"]), "live_actors": b["live_actors"]}))
PY
)
  echo "$RESULT" >&2
  RESULTS+=("$RESULT")
  cleanup
done
TRAINER_ENVS="1 64"; ((TRAINER)) || TRAINER_ENVS=""

# The single-process trainer on the same config, measured where the cluster's window lies: the
# cluster's 10 s warm-up after learning starts and 30 s window cover episodes ~5,000 to ~16,000
# at ~9k env steps/s (learning starts at episode 1024), so the trainer's rate is taken between
# its 5000- and 16000-episode rows: the same replay table size, the same point of training and
# a window of the same length. early_env_steps_per_s is the rate between the 2000- and
# 4000-episode rows (~5 s), what this benchmark reported before 2026-12-19.
for envs in $TRAINER_ENVS; do
  D=$WORK/train$envs
  TSET="--set=checkpoint.dir=$D/ckpt"; [[ -n $SET ]] && TSET="$TSET,$SET"
  $B/learner/rmarl-train "$TSET" --run_dir="$D" --episodes=16000 --envs="$envs" \
    --log_every=1000 --checkpoint_every=100000 2>"$WORK/train$envs.log"
  RESULT=$(python3 - "$D/metrics.jsonl" "$envs" <<'PY'
import json, sys
rows = {r["episodes"]: r for r in map(json.loads, open(sys.argv[1]))}
def rates(first, last):
    a, b = rows[first], rows[last]
    dt = b["wall_s"] - a["wall_s"]
    return (b["env_steps"] - a["env_steps"]) / dt, (b["updates"] - a["updates"]) / dt
steps, upd = rates(5000, 16000)
early, _ = rates(2000, 4000)
print(json.dumps({"mode": "single_process_trainer", "envs": int(sys.argv[2]),
                  "env_steps_per_s": round(steps, 1), "updates_per_s": round(upd, 2),
                  "env_steps_per_update": round(steps / upd, 1),
                  "window_episodes": [5000, 16000], "early_env_steps_per_s": round(early, 1)}))
PY
)
  echo "$RESULT" >&2
  RESULTS+=("$RESULT")
done
JSON="{\"benchmark\":\"e2e_bench\",\"window_s\":$WINDOW,\"results\":[$(IFS=,; echo "${RESULTS[*]}")]}"
echo "$JSON"
[[ -n $JSON_OUT ]] && echo "$JSON" > "$JSON_OUT"
exit 0
