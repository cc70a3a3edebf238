#!/usr/bin/env bash
# A real Prometheus (Debian's package) scrapes a tiny secured cluster on loopback: the learner's,
# the replay server's and the actor's /metrics (launch-local --actor_metrics), with the admin
# token. Its HTTP API must then return rmarl_learner_updates_total > 0, rmarl_replay_size > 0,
# the actor's acked transitions > 0 and at most the replay's inserts, and an updates counter
# that is the status RPC's (never above a count read after it, reaching one read before). Also:
# /metrics without the token is 401, on the learner and on the actor.
# Everything in its own temp dir, bounded; Prometheus listens on 127.0.0.1 only.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=$(cd "${BUILD_DIR:-build}" && pwd)
PROM=${PROMETHEUS:-/usr/bin/prometheus}
[[ -x $PROM ]] || { echo "prometheus_test: $PROM missing (scripts/setup.sh installs Debian's prometheus)" >&2; exit 1; }
source tests/scripts/tiny_cluster.sh
T=$(mktemp -d /tmp/rmarl_prom_test.XXXXXX)
PROM_PID=""
cleanup() {
  [[ -n "$PROM_PID" ]] && kill "$PROM_PID" 2>/dev/null && { wait "$PROM_PID" 2>/dev/null || true; }
  PROM_PID=""
  stop_tiny_cluster
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "prometheus_test: $*" >&2; tail -n 20 "$T/prom.log" "$T/out.txt" >&2 2>/dev/null || true; exit 1; }

start_tiny_cluster "$T/run" "$T/out.txt" --actor_metrics || fail "the cluster did not start"
read -r LM RM AM TOKEN < <(python3 -c '
import json,sys; e=json.load(open(sys.argv[1]))
hp = lambda u: u.split("//")[1].split("/")[0]
print(hp(e["dashboard"]), hp(e["replay_metrics"]), hp(e["actor_metrics"][0]), e["token_file"])' "$T/run/endpoints.json")

for target in "$LM" "$AM"; do
  code=$(python3 -c '
import sys, urllib.request, urllib.error
try: print(urllib.request.urlopen(sys.argv[1], timeout=5).status)
except urllib.error.HTTPError as e: print(e.code)' "http://$target/metrics")
  [[ $code == 401 ]] || fail "$target/metrics without a token answered $code, expected 401"
done

PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
cat > "$T/prometheus.yml" <<YML
global: {scrape_interval: 1s, evaluation_interval: 1s}
scrape_configs:
  - job_name: rmarl-learner
    authorization: {type: Bearer, credentials_file: $TOKEN}
    static_configs: [{targets: ['$LM']}]
  - job_name: rmarl-replay
    authorization: {type: Bearer, credentials_file: $TOKEN}
    static_configs: [{targets: ['$RM']}]
  - job_name: rmarl-actor
    authorization: {type: Bearer, credentials_file: $TOKEN}
    static_configs: [{targets: ['$AM']}]
YML
"$PROM" --config.file="$T/prometheus.yml" --storage.tsdb.path="$T/data" \
  --web.listen-address="127.0.0.1:$PORT" >"$T/prom.log" 2>&1 &
PROM_PID=$!
query() { python3 -c '
import json, sys, urllib.parse, urllib.request
u = sys.argv[1] + "/api/v1/query?" + urllib.parse.urlencode({"query": sys.argv[2]})
r = json.load(urllib.request.urlopen(u, timeout=5))["data"]["result"]
print(r[0]["value"][1] if r else "")' "http://127.0.0.1:$PORT" "$1"; }
ok=0
for _ in $(seq 1 90); do
  sleep 1
  u=$(query rmarl_learner_updates_total 2>/dev/null || true)
  if [[ -n $u ]] && python3 -c "import sys; sys.exit(0 if float('$u') > 0 else 1)"; then ok=1; break; fi
done
((ok)) || fail "Prometheus never saw rmarl_learner_updates_total > 0"
size=$(query rmarl_replay_size)
python3 -c "import sys; sys.exit(0 if float('${size:-0}') > 0 else 1)" || fail "rmarl_replay_size = '$size'"
# The actor's series: acked transitions, scraped no later than the replay's inserts were
# (queried in that order), can be no more than the inserts; both > 0.
for _ in $(seq 1 30); do
  acked=$(query 'rmarl_actor_transitions_acked_total')
  [[ -n $acked ]] && python3 -c "import sys; sys.exit(0 if float('$acked') > 0 else 1)" && break
  sleep 1
done
inserts=$(query rmarl_replay_inserts_total)
python3 -c "
import sys; a, i = float('${acked:-0}'), float('${inserts:-0}')
print(f'actor acked {a:.0f} transitions, replay inserted {i:.0f}')
sys.exit(0 if 0 < a <= i else 1)" || fail "actor acked '$acked' against replay inserts '$inserts'"
# Every /metrics port counts its own connections: each target that is up has answered
# Prometheus's scrapes, so its request counter is above 0 (bounded poll: 1 s scrapes).
for _ in $(seq 1 30); do
  up=$(query 'count(up == 1)')
  served=$(query 'count(rmarl_http_requests_total > 0)')
  [[ -n $up && $up == "$served" ]] && break
  sleep 1
done
[[ -n $up && $up == "$served" ]] || fail "$up targets up, but ${served:-no} rmarl_http_requests_total above 0"
echo "prometheus_test: rmarl_http_requests_total > 0 on all $up targets"
steps=$(query 'rmarl_actor_env_steps_total')
python3 -c "import sys; sys.exit(0 if float('${steps:-0}') >= float('$acked') else 1)" \
  || fail "actor env steps '$steps' below its acked transitions '$acked'"

# The series is the learner's own counter: what Prometheus scraped is never above the count
# the status RPC gives after the query, and it reaches a count the RPC gave before (polled,
# bounded: scrapes are 1 s apart). The two rates (Prometheus's over 10 s, the learner's own
# window) are printed as figures, not compared: they are measurements of wall-clock stretches.
status_field() {
  "$BUILD/tools/rmarlctl" status --run_dir="$T/run" --json 2>/dev/null | python3 -c '
import json, sys
print(json.loads(sys.stdin.readline())["status"][sys.argv[1]])' "$1"
}
before=$(status_field updates) || fail "the status RPC gave no update count"
reached=0
for _ in $(seq 1 60); do
  prom=$(query rmarl_learner_updates_total)
  after=$(status_field updates) || fail "the status RPC gave no update count"
  python3 -c "import sys; sys.exit(0 if float('${prom:-0}') <= float('$after') else 1)" \
    || fail "Prometheus has $prom updates, more than the status RPC's $after read after it"
  if python3 -c "import sys; sys.exit(0 if float('${prom:-0}') >= float('$before') else 1)"; then
    reached=1
    break
  fi
  sleep 1
done
((reached)) || fail "Prometheus's rmarl_learner_updates_total ($prom) never reached" \
  "the $before the status RPC reported before"
prom_rate=$(query 'rate(rmarl_learner_updates_total[10s])')
rpc_rate=$(status_field updates_per_s || true)
echo "prometheus_test: updates $before (status RPC) reached by Prometheus ($prom); rates," \
  "not checked: prometheus ${prom_rate:-none} upd/s, status RPC ${rpc_rate:-none} upd/s"
trap - EXIT
cleanup
echo "prometheus_test: ok"
exit 0
