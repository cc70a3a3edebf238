#!/usr/bin/env bash
# A cluster across network namespaces with the network failing under it (issue 33): the replay
# server, the learner, two actors and rmarlctl, each in a network namespace of its own, with
# faults injected one at a time, each followed by its check. Needs root (namespaces, veth
# pairs, iptables); about 3 minutes, bounded to 6.
#
#   scripts/netfault-test.sh [--faults LIST] [--keep] [--check_cleanup]
#
#   --faults LIST    comma-separated, run in this order whatever the order given (default
#                    all): delay, loss, partition-actor, partition-learner, host-loss,
#                    replay-restart; "none" runs the baseline and the final checks only
#   --keep           keep the temp dir (logs, metric samples, credentials) and say where
#   --check_cleanup  instead of the test: run it (--faults host-loss) in the background, send
#                    it SIGTERM while an actor is frozen and its link is down, and check that
#                    nothing of it is left: no namespace, /etc/netns dir or process
#
# Hosts. Namespaces TAG-replay (198.18.0.2), TAG-learner (.3), TAG-ctl (.4), TAG-a1 (.11),
# TAG-a2 (.12) and, after the host loss, TAG-a2b (.22), with TAG = rmarlnf<pid>. Each has an
# eth0, the end of a veth pair whose other end is a port of the bridge br0 in the switch
# namespace TAG-sw; the pairs are created inside TAG-sw and never exist in the root namespace.
# Addresses are RFC 2544's 198.18.0.0/24 with no route beyond it and IPv6 off, so no packet
# leaves the test's namespaces. Names (replay.nf.test, learner.nf.test, ...) come from
# /etc/netns/NS/hosts (and an empty resolv.conf), which `ip netns exec` mounts over /etc.
# A trap stops every process in those namespaces and deletes them (with them the veths, the
# bridge and their iptables rules) and the /etc/netns dirs on any exit, after a failure,
# SIGTERM or the watchdog too, and then checks that nothing with the tag is left.
#
# Security as deployed: scripts/make-certs.sh --actors 2 --hosts "<names and addresses>";
# both servers listen on their 198.18.0.x address with mutual TLS and the tokens file (gRPC
# and the HTTPS /metrics ports), each actor holds its own certificate and token, rmarlctl runs
# in TAG-ctl with admin's, and the /metrics scrapes use the read-only monitor token. Each
# actor serves /metrics on 127.0.0.1 of its own namespace, sampled there every 0.5 s for the
# whole run (a partition does not blind the sampler).
#
# Faults. Delay, jitter, loss and reordering: tests/netfault/netem_lite.cc (CMake target
# netem-lite; this kernel has no sch_netem), bound to NFQUEUE 0 in TAG-sw, where one rule in
# the FORWARD chain (br_netfilter) queues every IPv4 packet crossing the bridge: 25 +- 5 ms a
# crossing is a 50 ms RTT with +- 10 ms jitter on every link. Partitions: DROP rules on the
# host's bridge port (-m physdev) in TAG-sw, a silent black hole (no RST, no ICMP). Host loss:
# SIGSTOP, then the host's bridge port down: its connections stay half-open. The config is
# small (4 games per actor, batch 256, 1 learner thread) and limits.keepalive_time_ms and
# keepalive_timeout_ms are 2000 each, replay.checkpoint_interval_s 5.
#
# Checks, one verdict line each ("netfault-test: <fault>: ok (figures)"):
#   security            rmarlctl without a credential gets no answer; with monitor's it does
#   baseline            training runs; updates/s, env steps/s, weight-broadcast p50/p99 (the
#                       learner's rmarl_learner_weight_swap_seconds between two scrapes)
#   delay               the same at 50 ms RTT: training proceeds
#   loss                2% loss and 1% reordering: training proceeds, and the ledger holds: per
#                       actor, chunks acked (read before) <= chunks the replay stored for it <=
#                       chunks acked + unacked (read after), with no gap in its sequence
#   partition-actor     actor-1 cut off 20 s: its unacked chunks stay <= the queue bound, its
#                       env steps stop (backpressure); after the heal it resends (resent and
#                       reconnects grow), no chunk is refused, no gap, the ledger holds, and
#                       it takes the learner's newest weights again
#   partition-learner   the learner cut off 20 s: actors keep their weights version and stop
#                       at their bounds (no env step in the second half); after the heal
#                       updates and versions advance
#   host-loss           actor-2 frozen and its link down: both servers close its connections
#                       within the keepalive bound (no ESTABLISHED socket to it; the replay's
#                       open Insert streams drop; the learner marks it dead); a replacement with
#                       actor-2's credentials joins from a fresh namespace, address and veth
#   replay-restart      SIGKILL of the replay server under load and a restart on the same
#                       checkpoint dir: restored, and the acked transitions lost are at most
#                       2/3 of what was written in the 3 checkpoint intervals before the kill
#   end                 actors stopped (flushed): each wrote every transition it made (env
#                       steps = transitions acked); every acked transition is in the replay's
#                       total_inserts but for the restart's loss, and none is there twice
#                       (inserts = acked + the frozen host's stored-but-unseen acks - lost);
#                       no actor's weights version ever decreased (every sample); the servers
#                       still answer and `rmarlctl health` passes; nothing is left behind
# Then a JSON line of the figures. Exit 0 when every check passed, 1 on the first that failed
# (with the logs' tails), 2 on bad arguments or a missing tool, 143 on SIGTERM. BUILD_DIR
# (default build) holds the binaries; NETFAULT_HOLD=1 keeps a failed run's cluster up (until
# its temp dir's HOLD file is removed, or the watchdog) to look at.
set -euo pipefail
cd "$(dirname "$0")/.."
ALL_FAULTS=(delay loss partition-actor partition-learner host-loss replay-restart)
FAULTS=all KEEP=0 CHECK_CLEANUP=0 TAG=""
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
while (($#)); do
  case "$1" in
    --faults) FAULTS=$2; shift 2 ;;
    --faults=*) FAULTS=${1#*=}; shift ;;
    --keep) KEEP=1; shift ;;
    --check_cleanup) CHECK_CLEANUP=1; shift ;;
    --tag) TAG=$2; shift 2 ;;  # Internal (--check_cleanup names its child's tag).
    -h|--help) usage; exit 0 ;;
    *) echo "netfault-test: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ $FAULTS == all ]] && FAULTS=$(IFS=,; echo "${ALL_FAULTS[*]}")
[[ $FAULTS == none ]] && FAULTS=""
declare -A RUN_FAULT=()
for f in ${FAULTS//,/ }; do
  [[ " ${ALL_FAULTS[*]} " == *" $f "* ]] || { echo "netfault-test: unknown fault '$f' (${ALL_FAULTS[*]}, all, none)" >&2; exit 2; }
  RUN_FAULT[$f]=1
done
runs() { [[ -n ${RUN_FAULT[$1]:-} ]]; }
say() { echo "netfault-test: $*"; }
[[ $(id -u) -eq 0 ]] || { echo "netfault-test: run as root (network namespaces, veth pairs, iptables)" >&2; exit 2; }
PY=/usr/bin/python3  # Debian's, not whatever python3 comes first on PATH.
now() { date +%s.%N; }
since() { "$PY" -c "import time; print(f'{time.time() - $1:.1f}')"; }  # Seconds since T.
IPT=$(command -v iptables-legacy || command -v iptables || true)
for tool in ip ss openssl timeout "$PY" "$IPT"; do
  command -v "$tool" >/dev/null || { echo "netfault-test: $tool not found (iproute2, iptables, openssl, python3)" >&2; exit 2; }
done
START=$(date +%s)
LIMIT_S=345  # The watchdog: with the cleanup, within 6 minutes.

# ---- --check_cleanup: SIGTERM to a run mid-fault, then nothing of it may be left. ----
if ((CHECK_CLEANUP)); then
  CTAG=rmarlnfc$$
  OUT=$(mktemp /tmp/rmarl_netfault_cleanup.XXXXXX)
  trap 'rm -f "$OUT"' EXIT
  "$0" --faults host-loss --tag "$CTAG" --keep >"$OUT" 2>&1 &
  CHILD=$!
  for _ in $(seq 1 480); do  # Until the actor is frozen and its link down (at most 240 s).
    grep -q "host-loss: actor-2 frozen" "$OUT" && break
    kill -0 "$CHILD" 2>/dev/null || break
    sleep 0.5
  done
  grep -q "host-loss: actor-2 frozen" "$OUT" || { cat "$OUT" >&2; echo "netfault-test: FAIL: the run never froze actor-2" >&2; exit 1; }
  CT=$(sed -n 's/^netfault-test: temp dir \(.*\)$/\1/p' "$OUT" | head -n1)
  t0=$(date +%s.%N)
  kill -TERM "$CHILD"
  rc=0
  # Bounded: the child's trap ends its processes (at most 5 s each round) and deletes.
  for _ in $(seq 1 120); do kill -0 "$CHILD" 2>/dev/null || break; sleep 0.5; done
  if kill -0 "$CHILD" 2>/dev/null; then cat "$OUT" >&2; echo "netfault-test: FAIL: the run did not end within 60 s of SIGTERM" >&2; exit 1; fi
  wait "$CHILD" || rc=$?
  secs=$(since "$t0")
  left=$(ip netns list | awk -v t="$CTAG-" 'index($1, t) == 1 {print $1}')
  dirs=$(ls -d /etc/netns/"$CTAG"-* 2>/dev/null || true)
  procs=""
  for p in /proc/[0-9]*; do  # The run's binaries, samplers and netem-lite live in CT/bin.
    cmd=$(tr '\0' ' ' < "$p/cmdline" 2>/dev/null || true)
    [[ -n $CT && $cmd == *"$CT/"* ]] && procs+=" ${p#/proc/}"
  done
  ifs=$(ip -o link show | awk -F': ' '{print $2}' | grep -E '^(v-(replay|learner|ctl|a1|a2|a2b)|br0)(@|$)' || true)
  [[ -n $CT ]] && rm -rf "$CT"
  sed 's/^/  run: /' "$OUT"
  [[ $rc == 143 ]] || { echo "netfault-test: FAIL: the run exited $rc on SIGTERM, not 143" >&2; exit 1; }
  [[ -z $left && -z $dirs && -z $procs && -z $ifs ]] || {
    echo "netfault-test: FAIL: left after SIGTERM: namespaces [$left] dirs [$dirs] processes [$procs] root links [$ifs]" >&2; exit 1; }
  say "cleanup after SIGTERM: ok (exit 143 in $secs s with actor-2 frozen and its link down; no namespace, /etc/netns dir, process or link of $CTAG left)"
  exit 0
fi

# ---- Binaries (copies: the build dir may be rebuilt meanwhile), temp dir, names. ----
BUILD=$(cd "${BUILD_DIR:-build}" && pwd)
if [[ ! -x $BUILD/tests/netem-lite ]]; then
  cmake --build "$BUILD" -j1 --target netem-lite >/dev/null || { echo "netfault-test: building netem-lite failed" >&2; exit 1; }
fi
T=$(mktemp -d /tmp/rmarl_netfault.XXXXXX)
mkdir -p "$T/bin" "$T/logs" "$T/samples" "$T/scrapes" "$T/ckpt"
for b in replay/rmarl-replay learner/rmarl-learner actor/rmarl-actor tools/rmarlctl tests/netem-lite; do
  [[ -x $BUILD/$b ]] || { echo "netfault-test: $BUILD/$b is not built" >&2; rm -rf "$T"; exit 2; }
  cp "$BUILD/$b" "$T/bin/"
done
cp tests/netfault/netfault_probe.py "$T/bin/"
cp deploy/configs/simple_spread.textproto "$T/config.textproto"  # The shipped config, and:
PROBE=("$PY" "$T/bin/netfault_probe.py")
TAG=${TAG:-rmarlnf$$}
SW=$TAG-sw
NSES=()          # Every namespace made, for the trap.
MADE_ETC_NETNS=0
declare -A PID=() IP=()
IP[replay]=198.18.0.2 IP[learner]=198.18.0.3 IP[ctl]=198.18.0.4
IP[a1]=198.18.0.11 IP[a2]=198.18.0.12 IP[a2b]=198.18.0.22
REPLAY=replay.nf.test:50051 LEARNER=learner.nf.test:50052
REPLAY_METRICS=https://replay.nf.test:50061/metrics LEARNER_METRICS=https://learner.nf.test:50062/metrics
say "temp dir $T"
say "tag $TAG"

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  set +e  # Clean up everything, whatever fails on the way.
  [[ -n ${WATCHDOG:-} ]] && kill -TERM "$WATCHDOG" 2>/dev/null
  [[ -e $T/watchdog ]] && echo "netfault-test: FAIL: the run passed the ${LIMIT_S} s watchdog" >&2
  # Every process in the test's namespaces is one this test started (or their children).
  local ns p round
  local -A seen=()
  for ns in "${NSES[@]}"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do seen[$p]=1; done
  done
  for p in "${PID[@]}"; do kill -0 "$p" 2>/dev/null && seen[$p]=1; done
  local pids=("${!seen[@]}")
  {  # (bash's notices of jobs it reaps killed go nowhere)
    for round in TERM KILL; do
      for p in "${pids[@]}"; do kill -CONT "$p"; kill "-$round" "$p"; done
      for _ in $(seq 1 50); do
        local alive=0
        for p in "${pids[@]}"; do kill -0 "$p" && alive=1; done
        ((alive)) || break
        sleep 0.1
      done
    done
    wait
  } 2>/dev/null
  for ns in "${NSES[@]}"; do ip netns del "$ns" 2>/dev/null || true; done
  rm -rf /etc/netns/"$TAG"-*
  ((MADE_ETC_NETNS)) && rmdir /etc/netns 2>/dev/null
  # Nothing of the tag may be left.
  local left dirs
  left=$(ip netns list | awk -v t="$TAG-" 'index($1, t) == 1 {print $1}')
  dirs=$(ls -d /etc/netns/"$TAG"-* 2>/dev/null || true)
  if [[ -n $left || -n $dirs ]]; then
    echo "netfault-test: FAIL: left after cleanup: namespaces [$left] dirs [$dirs]" >&2
    ((rc == 0)) && rc=1
  elif ((rc == 143)) && [[ ! -e $T/watchdog ]]; then
    say "stopped by SIGTERM: ${#NSES[@]} namespaces deleted, ${#pids[@]} processes ended, none of $TAG left"
  elif ((rc == 0)); then
    say "cleanup: ok (${#NSES[@]} namespaces with their veths, bridge and rules deleted, /etc/netns/$TAG-* removed, ${#pids[@]} processes ended; none of $TAG left; $(( $(date +%s) - START )) s in all)"
  fi
  if ((rc != 0)) && [[ $rc != 143 || -e $T/watchdog ]]; then
    echo "netfault-test: FAILED (exit $rc); the logs' tails:" >&2
    for f in "$T"/logs/*.log; do [[ -e $f ]] && tail -n 12 "$f" | sed "s|^|  $(basename "$f"): |" >&2; done
  fi
  if ((KEEP)); then echo "netfault-test: kept $T" >&2; else rm -rf "$T"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
fail() {
  echo "netfault-test: FAIL: $*" >&2
  if [[ -n ${NETFAULT_HOLD:-} ]]; then
    touch "$T/HOLD"
    echo "netfault-test: holding (NETFAULT_HOLD): rm $T/HOLD to clean up" >&2
    while [[ -e $T/HOLD ]]; do pause 1; done
  fi
  exit 1
}
# An interruptible sleep (a trapped SIGTERM ends `wait` at once, not a foreground sleep).
pause() { sleep "$1" & wait $!; }
# The watchdog: SIGTERM to this script past LIMIT_S (the trap then cleans up).
( trap 'kill $sp 2>/dev/null; exit 0' TERM; sleep "$LIMIT_S" & sp=$!; wait $sp; touch "$T/watchdog"; kill -TERM $$ ) &
WATCHDOG=$!

# ---- The network: a switch namespace with a bridge, one namespace and veth per host. ----
MADE_ETC_NETNS=0
[[ -d /etc/netns ]] || MADE_ETC_NETNS=1
ip netns add "$SW"; NSES+=("$SW")
ip -n "$SW" link set lo up
ip -n "$SW" link add br0 type bridge
ip -n "$SW" link set br0 up
ip netns exec "$SW" sysctl -qw net.bridge.bridge-nf-call-iptables=1  # This namespace's own.
ip netns exec "$SW" "$IPT" -N NF_PART
ip netns exec "$SW" "$IPT" -A FORWARD -j NF_PART
HOSTS_FILE=$T/hosts
{
  echo "127.0.0.1 localhost"
  echo "${IP[replay]} replay.nf.test"
  echo "${IP[learner]} learner.nf.test"
  echo "${IP[ctl]} ctl.nf.test"
  echo "${IP[a1]} actor-1.nf.test"
  echo "${IP[a2]} actor-2.nf.test"
  echo "${IP[a2b]} actor-2b.nf.test"
} > "$HOSTS_FILE"
# add_host NAME: namespace TAG-NAME, its /etc/netns files, a veth from TAG-sw's bridge.
add_host() {
  local name=$1 ns=$TAG-$1
  ip netns add "$ns"; NSES+=("$ns")
  mkdir -p "/etc/netns/$ns"
  cp "$HOSTS_FILE" "/etc/netns/$ns/hosts"
  echo "# netfault-test: no DNS; names are in hosts" > "/etc/netns/$ns/resolv.conf"
  ip -n "$SW" link add "v-$name" type veth peer name eth0 netns "$ns"
  ip -n "$SW" link set "v-$name" master br0 up
  ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 net.ipv6.conf.default.disable_ipv6=1
  ip -n "$ns" addr add "${IP[$name]}/24" dev eth0
  ip -n "$ns" link set lo up
  ip -n "$ns" link set eth0 up
}
for h in replay learner ctl a1 a2; do add_host "$h"; done
inns() { local ns=$TAG-$1; shift; ip netns exec "$ns" "$@"; }
# No route out of any host namespace: only the /24 and loopback.
for h in replay learner ctl a1 a2; do
  [[ -z $(ip -n "$TAG-$h" route show default) ]] || fail "$h has a default route"
done

# ---- Credentials, as deployed: the servers' certificates name the hosts. ----
CRED=$T/credentials
scripts/make-certs.sh "$CRED" --actors 2 \
  --hosts "replay.nf.test learner.nf.test ${IP[replay]} ${IP[learner]}" >/dev/null
MON=(--token "$CRED/monitor.token" --ca "$CRED/ca.pem")
ADMIN=(--tls_ca="$CRED/ca.pem" --tls_cert="$CRED/admin.pem" --tls_key="$CRED/admin.key"
       --token_file="$CRED/admin.token")

# ---- The cluster. ----
CKPT_S=5
MAX_UNACKED=16
KA_MS=2000
SET="checkpoint.dir=$T/ckpt,learner.max_env_steps=1000000000,learner.threads=1"
SET+=",learner.parallel_agents=false,learner.actor_timeout_s=5,learner.publish_every_updates=10"
SET+=",algorithm.batch_size=256,algorithm.learning_starts=2560,replay.capacity=50000"
SET+=",replay.rate_limiter.min_size_to_sample=2560,replay.checkpoint_interval_s=$CKPT_S"
SET+=",actors.envs_per_actor=4,actors.chunk_transitions=200,actors.max_unacked_chunks=$MAX_UNACKED"
SET+=",limits.keepalive_time_ms=$KA_MS,limits.keepalive_timeout_ms=$KA_MS"
SET+=",addresses.replay=$REPLAY,addresses.learner=$LEARNER"
SRV=(--tls_ca="$CRED/ca.pem" --tokens_file="$CRED/tokens.txt")
start_replay() {
  ip netns exec "$TAG-replay" "$T/bin/rmarl-replay" --config="$T/config.textproto" --set="$SET" \
    --listen="${IP[replay]}:50051" --checkpoint_dir="$T/ckpt/replay" \
    --http_listen="${IP[replay]}:50061" "${SRV[@]}" \
    --tls_cert="$CRED/replay.pem" --tls_key="$CRED/replay.key" >>"$T/logs/replay.log" 2>&1 &
  PID[replay]=$!
}
start_learner() {
  ip netns exec "$TAG-learner" "$T/bin/rmarl-learner" --config="$T/config.textproto" --set="$SET" \
    --listen="${IP[learner]}:50052" --replay="$REPLAY" --run_dir="$T/learner" \
    --http_listen="${IP[learner]}:50062" "${SRV[@]}" \
    --tls_cert="$CRED/learner.pem" --tls_key="$CRED/learner.key" \
    --token_file="$CRED/learner.token" --log_every_s=5 >>"$T/logs/learner.log" 2>&1 &
  PID[learner]=$!
}
# start_actor HOST N: actor-N's credentials in namespace HOST, and its sampler there.
start_actor() {
  local host=$1 n=$2
  ip netns exec "$TAG-$host" "$T/bin/rmarl-actor" --config="$T/config.textproto" --set="$SET" \
    --replay="$REPLAY" --learner="$LEARNER" --tls_cert="$CRED/actor-$n.pem" --tls_key="$CRED/actor-$n.key" --tls_ca="$CRED/ca.pem" \
    --token_file="$CRED/actor-$n.token" --tokens_file="$CRED/tokens.txt" \
    --http_listen=127.0.0.1:9100 >>"$T/logs/$host.log" 2>&1 &
  PID[$host]=$!
  ip netns exec "$TAG-$host" "${PROBE[@]}" sample http://127.0.0.1:9100/metrics \
    "$T/samples/$host.jsonl" --interval 0.5 "${MON[@]}" >>"$T/logs/sampler-$host.log" 2>&1 &
  PID[sampler-$host]=$!
}
# actor-N's id: its token's name's (base/stable_hash.h: FNV-1a 64, 47 bits, odd).
actor_id() { "$PY" -c '
import sys
h = 0xcbf29ce484222325
for b in sys.argv[1].encode():
    h = ((h ^ b) * 0x100000001b3) % 2**64
print((h & 0x7fffffffffff) | 1)' "actor-$1"; }
ID1=$(actor_id 1) ID2=$(actor_id 2)
alive() { kill -0 "${PID[$1]}" 2>/dev/null || fail "$1 exited: $(tail -n 5 "$T/logs/$1.log" 2>/dev/null | tr '\n' '|')"; }

# status FILE: the status as JSON ({"status":..., "replay":...}) into FILE; 1 if no answer.
status() {
  timeout 15 ip netns exec "$TAG-ctl" "$T/bin/rmarlctl" status --learner="$LEARNER" \
    --replay="$REPLAY" "${ADMIN[@]}" --json --timeout_s=5 2>>"$T/logs/ctl.log" | head -n1 > "$1.tmp" || true
  [[ -s $1.tmp ]] || { rm -f "$1.tmp"; return 1; }
  mv "$1.tmp" "$1"
}
# field EXPR [FILE]: a Python expression over s (status) and r (replay info), of FILE or a
# status read now; empty (and 1) if the learner or the replay server does not answer.
field() {
  local f=${2:-$T/st.json}
  if [[ -z ${2:-} ]]; then status "$f" || return 1; fi
  "$PY" -c '
import json, sys
j = json.loads(open(sys.argv[2]).readline()); s, r = j["status"], j.get("replay") or {}
act = {int(a["actor_id"]): a for a in s.get("actors", [])}
seq = {int(a["actor_id"]): a for a in r.get("actors", [])}
print(eval(sys.argv[1]))' "$1" "$f" 2>>"$T/logs/ctl.log"
}
# wait_for SECONDS EXPR what: until EXPR is True (polled about every second; bounded).
wait_for() {
  local end=$(( $(date +%s) + $1 ))
  while (( $(date +%s) < end )); do
    [[ $(field "$2" || true) == True ]] && return 0
    for p in replay learner; do alive "$p"; done
    pause 0.5
  done
  fail "$3 (not within $1 s: $2)"
}
# scrape replay|learner FILE: that server's /metrics (HTTPS, the monitor token) from TAG-ctl.
scrape() {
  local url=$REPLAY_METRICS
  [[ $1 == learner ]] && url=$LEARNER_METRICS
  timeout 10 ip netns exec "$TAG-ctl" "${PROBE[@]}" scrape "$url" "${MON[@]}" > "$2" 2>>"$T/logs/ctl.log"
}
# sample HOST KEY: KEY of HOST's newest good metrics sample (empty if none).
sample() {
  "$PY" -c '
import json, sys
for line in reversed(open(sys.argv[1]).readlines()):
    try: s = json.loads(line)
    except ValueError: continue
    if s.get("ok") and sys.argv[2] in s["m"]:
        print(int(s["m"][sys.argv[2]])); break' "$T/samples/$1.jsonl" "$2" 2>/dev/null || true
}
# window HOST T0 T1 KEY...: HOST's samples between T0 and T1 (JSON, see netfault_probe.py).
window() { local h=$1; shift; "${PROBE[@]}" window "$T/samples/$h.jsonl" "$@"; }
# The ledger, for actors "HOST:ID ..." (while nothing lost acked chunks): a sample of each
# taken before a replay Info and one taken after it must bracket what the replay stored for
# that actor's incarnation: acked_before <= stored <= acked_after + unacked_after, and its
# sequence has no gap (stored chunks = last sequence + 1). Sets LEDGER ("HOST stored N ...")
# or fails with the reason, naming PHASE. Not in a subshell (it pauses).
ledger() {
  local phase=$1 t_a t_b
  shift
  t_a=$(now)
  status "$T/ledger.json" || fail "$phase: ledger: no status"
  t_b=$(now)
  pause 1.2  # For a sample taken wholly after the Info call (the samplers run every 0.5 s).
  LEDGER=$("$PY" - "$T/ledger.json" "$t_a" "$t_b" "$T/samples" "$@" <<'PY'
import json, sys
st, ta, tb, d = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
r = json.loads(open(st).readline())["replay"]
seq = {int(a["actor_id"]): a for a in r.get("actors", [])}
out = []
def bad(msg):
    print(msg)
    sys.exit(1)
for spec in sys.argv[5:]:
    host, aid = spec.split(":")
    ss = []
    for line in open(f"{d}/{host}.jsonl"):
        try: s = json.loads(line)
        except ValueError: continue
        if s.get("ok"): ss.append(s)
    before = [s for s in ss if s["te"] < ta]
    after = [s for s in ss if s["t"] > tb]
    if not before or not after:
        bad(f"ledger: {host}: no sample before or after the Info call")
    b, a = before[-1]["m"], after[0]["m"]
    e = seq.get(int(aid))
    if e is None:
        bad(f"ledger: {host}: the replay server has no sequence entry for actor id {aid}")
    stored, last = int(e.get("chunks", 0)), int(e.get("last_sequence", 0))
    lo = int(b["rmarl_actor_chunks_acked_total"])
    hi = int(a["rmarl_actor_chunks_acked_total"] + a["rmarl_actor_unacked_chunks"])
    if stored != last + 1:
        bad(f"ledger: {host}: the replay stored {stored} chunks of sequences 0..{last}: a gap")
    if not lo <= stored <= hi:
        bad(f"ledger: {host}: acked before {lo}, stored {stored}, acked + unacked after {hi}")
    out.append(f"{host} stored {stored} chunks (acked {lo}..{hi})")
print("; ".join(out))
PY
) || fail "$phase: $LEDGER"
}
# rates SECONDS: updates/s, env steps/s and the broadcast latency over a window, into
# UPS EPS SWAPS P50 P99 (ms). Not in a subshell (it pauses).
rates() {
  local t0 t1 n p50 p99
  scrape learner "$T/scrapes/h0.json" || fail "the learner's /metrics did not answer"
  status "$T/r0.json" || fail "no status"; t0=$(now)
  pause "$1"
  scrape learner "$T/scrapes/h1.json" || fail "the learner's /metrics did not answer"
  status "$T/r1.json" || fail "no status"; t1=$(now)
  read -r n p50 p99 < <("${PROBE[@]}" quantiles "$T/scrapes/h0.json" "$T/scrapes/h1.json" \
    rmarl_learner_weight_swap_seconds 0.5 0.99)
  read -r UPS EPS SWAPS P50 P99 < <("$PY" -c '
import json, sys
a, b = (json.loads(open(f).readline())["status"] for f in sys.argv[1:3])
d = float(sys.argv[4]) - float(sys.argv[3])
ups = (int(b["updates"]) - int(a["updates"])) / d
eps = (int(b["env_steps"]) - int(a["env_steps"])) / d
n, p50, p99 = int(sys.argv[5]), float(sys.argv[6] or 0) * 1e3, float(sys.argv[7] or 0) * 1e3
print(f"{ups:.1f} {eps:.0f} {n} {p50:.1f} {p99:.1f}")' "$T/r0.json" "$T/r1.json" "$t0" "$t1" "$n" "${p50:-0}" "${p99:-0}")
  [[ -n ${P99:-} ]] || fail "no rates from the status and the learner's /metrics"
}
# netem ARGS...: netem-lite on queue 0 in TAG-sw, and the rule that queues every packet
# crossing the bridge; netem_off stops both and sets NETEM_COUNTS (its JSON line). Not in a
# subshell: netem-lite is this shell's child.
netem() {
  ip netns exec "$SW" "$T/bin/netem-lite" --queue 0 "$@" >"$T/netem.json" 2>>"$T/logs/netem.log" &
  PID[netem]=$!
  pause 0.3
  alive netem
  inns sw "$IPT" -A FORWARD -j NFQUEUE --queue-num 0 --queue-bypass
}
netem_off() {
  inns sw "$IPT" -D FORWARD -j NFQUEUE --queue-num 0 --queue-bypass
  # Still running, or the phase ran (partly) without it: the rule bypasses an unbound queue.
  kill -0 "${PID[netem]}" 2>/dev/null || fail "netem-lite ended during the phase: $(tail -n 3 "$T/logs/netem.log" | tr '\n' ' ')"
  kill -TERM "${PID[netem]}"
  local rc=0
  wait "${PID[netem]}" || rc=$?
  unset 'PID[netem]'
  ((rc == 0)) && [[ -s $T/netem.json ]] || fail "netem-lite exited $rc: $(tail -n 3 "$T/logs/netem.log" | tr '\n' ' ')"
  NETEM_COUNTS=$(cat "$T/netem.json")
}
# partition HOST: HOST's bridge port dropped both ways for PART_S s, then healed; sets TP and
# TH, the cut's and the heal's times.
partition() {
  TP=$(now)
  inns sw "$IPT" -A NF_PART -m physdev --physdev-in "v-$1" -j DROP
  inns sw "$IPT" -A NF_PART -m physdev --physdev-out "v-$1" -j DROP
  pause "$PART_S"
  TH=$(now)
  inns sw "$IPT" -F NF_PART
}
# connections NS IP: ESTABLISHED TCP connections in namespace NS to or from IP.
connections() { inns "$1" ss -Htn state established "( dst $2 or src $2 )" | wc -l; }

start_replay
start_learner
start_actor a1 1
start_actor a2 2
say "cluster: replay ${IP[replay]}, learner ${IP[learner]}, actor-1 ${IP[a1]}, actor-2 ${IP[a2]}, rmarlctl ${IP[ctl]} (mutual TLS, per-actor tokens)"
wait_for 150 'int(s["updates"]) > 0 and s["live_actors"] == 2 and all(int(a["policy_version"]) > 0 for a in s["actors"])' \
  "training did not start with 2 live actors holding weights"
for h in a1 a2; do
  [[ -n $(sample "$h" rmarl_actor_policy_version) ]] || fail "$h's /metrics sampler has no sample"
done
say "cluster up after $(( $(date +%s) - START )) s"
# Security as deployed: off loopback, no credential gets an answer; monitor's reads.
if timeout 15 ip netns exec "$TAG-ctl" "$T/bin/rmarlctl" status --learner="$LEARNER" \
     --tls_ca="$CRED/ca.pem" --timeout_s=5 >"$T/logs/anon.log" 2>&1; then
  fail "rmarlctl status without a client certificate or token was answered"
fi
timeout 15 ip netns exec "$TAG-ctl" "$T/bin/rmarlctl" status --learner="$LEARNER" --replay="$REPLAY" \
  --tls_ca="$CRED/ca.pem" --tls_cert="$CRED/monitor.pem" --tls_key="$CRED/monitor.key" \
  --token_file="$CRED/monitor.token" --timeout_s=5 >"$T/logs/monitor.log" 2>&1 ||
  fail "rmarlctl status with the monitor credential: $(tail -n 2 "$T/logs/monitor.log")"
say "security: ok (servers on ${IP[replay]} and ${IP[learner]} with mutual TLS and tokens; no credential: $(tail -n 1 "$T/logs/anon.log" | cut -c1-90)...; monitor's status answered)"

# ---- Baseline and 50 ms RTT: rates and broadcast latency. ----
WIN=20
rates $WIN; UPS0=$UPS EPS0=$EPS N0=$SWAPS P50_0=$P50 P99_0=$P99
say "baseline (no delay): ok ($UPS0 updates/s, $EPS0 env steps/s, broadcast p50 $P50_0 ms p99 $P99_0 ms over $N0 swaps)"
((N0 > 0)) || fail "no weight swap was reported in the baseline window"

if runs delay; then
  netem --delay_ms 25 --jitter_ms 5 --seed 1
  rtt=$(inns a1 "$PY" -c '
import socket, time
r = []
for _ in range(5):
    t = time.time(); s = socket.create_connection(("replay.nf.test", 50051), timeout=5); r.append(time.time() - t); s.close()
print(f"{sorted(r)[2] * 1e3:.0f}")')
  u0=$(field 'int(s["updates"])') || fail "no status at 50 ms RTT"
  rates $WIN; UPS1=$UPS EPS1=$EPS N1=$SWAPS P50_1=$P50 P99_1=$P99
  u1=$(field 'int(s["updates"])') || fail "no status at 50 ms RTT"
  netem_off
  ((u1 > u0)) || fail "delay: updates did not advance at 50 ms RTT ($u0 -> $u1)"
  ((N1 > 0)) || fail "delay: no weight swap was reported at 50 ms RTT"
  "$PY" -c "import sys; sys.exit(0 if 40 <= $rtt <= 80 else 1)" || fail "delay: a TCP connect took $rtt ms, not about 50"
  say "delay 50 ms RTT +- 10 ms: ok ($UPS1 updates/s, $EPS1 env steps/s, broadcast p50 $P50_1 ms p99 $P99_1 ms over $N1 swaps; TCP connect $rtt ms; netem-lite $NETEM_COUNTS)"
fi

if runs loss; then
  rej0=$(field 'int(r["rejected_chunks"])') || fail "no status"
  netem --delay_ms 0 --jitter_ms 0 --loss 0.02 --reorder 0.01 --reorder_extra_ms 20 --seed 2
  u0=$(field 'int(s["updates"])') || fail "no status under loss"
  rates $WIN; UPS2=$UPS EPS2=$EPS N2=$SWAPS P50_2=$P50 P99_2=$P99
  u1=$(field 'int(s["updates"])') || fail "no status under loss"
  netem_off
  ((u1 > u0)) || fail "loss: updates did not advance under 2% loss ($u0 -> $u1)"
  ledger loss "a1:$ID1" "a2:$ID2"
  rej1=$(field 'int(r["rejected_chunks"])') || fail "no status"
  ((rej1 == rej0)) || fail "loss: the replay server refused $((rej1 - rej0)) chunks"
  say "loss 2% reorder 1%: ok ($UPS2 updates/s, $EPS2 env steps/s, broadcast p50 $P50_2 ms p99 $P99_2 ms; ledger: $LEDGER; netem-lite $NETEM_COUNTS)"
fi

# ---- Partition actor-1 for 20 s. ----
PART_S=20
if runs partition-actor; then
  read -r rej0 dup0 < <(field 'int(r["rejected_chunks"]), int(r["duplicate_chunks"])' | tr -d '(),') || fail "no status"
  resent0=$(sample a1 rmarl_actor_chunks_resent_total); rc0=$(sample a1 rmarl_actor_replay_reconnects_total)
  partition a1; tp=$TP th=$TH
  alive a1
  # During: unacked <= the bound, and no env step in the second half (backpressure).
  wjs=$(window a1 "$tp" "$th" rmarl_actor_unacked_chunks rmarl_actor_backpressure_waits_total rmarl_actor_chunks_acked_total)
  half=$(window a1 "$("$PY" -c "print($tp + $PART_S / 2)")" "$th" rmarl_actor_env_steps_total)
  read -r maxu bpw steps_half gap < <("$PY" -c '
import json, sys
w, h = json.loads(sys.argv[1]), json.loads(sys.argv[2])
u, b, e = w["rmarl_actor_unacked_chunks"], w["rmarl_actor_backpressure_waits_total"], h["rmarl_actor_env_steps_total"]
print(int(u[3]), int(b[1] - b[0]), int(e[1] - e[0]), max(w["max_gap_s"], h["max_gap_s"]))' "$wjs" "$half")
  "$PY" -c "import sys; sys.exit(0 if $gap < 3 else 1)" || fail "partition-actor: actor-1's /metrics did not answer for $gap s"
  ((maxu <= MAX_UNACKED)) || fail "partition-actor: actor-1 held $maxu unacked chunks, over the bound $MAX_UNACKED"
  ((steps_half == 0)) || fail "partition-actor: actor-1 made $steps_half env steps in the partition's second half (no backpressure)"
  # Backpressure: the queue filled to its bound and the actor stopped stepping (a wait that
  # began before the partition and lasted through it counts once in backpressure_waits).
  ((maxu == MAX_UNACKED)) || fail "partition-actor: actor-1's queue never filled ($maxu of $MAX_UNACKED): no backpressure"
  # After: acks again (recovery), resent and reconnected, no refusal, no gap.
  acked_h=$(sample a1 rmarl_actor_chunks_acked_total)
  rec=""
  for _ in $(seq 1 60); do
    a=$(sample a1 rmarl_actor_chunks_acked_total)
    if ((a > acked_h)); then rec=$(since "$th"); break; fi
    pause 0.5
  done
  [[ -n $rec ]] || fail "partition-actor: actor-1 got no ack within 30 s of the heal"
  # And newer weights: its stream from the learner is back too.
  ver_h=$(field "int(s['weights_version'])") || fail "no status"
  wrec=""
  for _ in $(seq 1 60); do
    if (( $(sample a1 rmarl_actor_policy_version) >= ver_h )); then wrec=$(since "$th"); break; fi
    pause 0.5
  done
  [[ -n $wrec ]] || fail "partition-actor: actor-1's weights did not reach version $ver_h within 30 s of the heal (it holds $(sample a1 rmarl_actor_policy_version))"
  resent1=$(sample a1 rmarl_actor_chunks_resent_total); rc1=$(sample a1 rmarl_actor_replay_reconnects_total)
  ((rc1 > rc0)) || fail "partition-actor: actor-1 never reconnected"
  ((resent1 > resent0)) || fail "partition-actor: actor-1 resent nothing"
  gaps=$(sample a1 rmarl_actor_gaps_accepted_total)
  ((gaps == 0)) || fail "partition-actor: actor-1 had $gaps sequence gaps accepted"
  ledger partition-actor "a1:$ID1" "a2:$ID2"
  read -r rej1 dup1 < <(field 'int(r["rejected_chunks"]), int(r["duplicate_chunks"])' | tr -d '(),') || fail "no status"
  ((rej1 == rej0)) || fail "partition-actor: the replay server refused $((rej1 - rej0)) chunks"
  REC_A=$rec REC_AW=$wrec
  say "partition-actor 20 s: ok (unacked chunks <= $maxu of $MAX_UNACKED, the queue full and" \
    "no env step in the last 10 s (backpressure); after the heal: first ack in $rec s," \
    "the learner's latest weights in $wrec s," \
    "$((resent1 - resent0)) chunks resent in order, $((rc1 - rc0)) reconnects," \
    "$((dup1 - dup0)) duplicates recognized, 0 refused, no gap; ledger: $LEDGER)"
fi

# ---- Partition the learner for 20 s. ----
if runs partition-learner; then
  read -r u0 v0 < <(field 'int(s["updates"]), int(s["weights_version"])' | tr -d '(),') || fail "no status"
  partition learner; tp=$TP th=$TH
  alive learner; alive a1; alive a2
  # During: each actor kept one weights version (from 2 s in: one in flight may land), stayed
  # within its queue bound and kept its process serving.
  figs=""
  for h in a1 a2; do
    w=$(window "$h" "$("$PY" -c "print($tp + 2)")" "$th" rmarl_actor_policy_version rmarl_actor_unacked_chunks rmarl_actor_env_steps_total)
    read -r vmin vmax maxu de gapw < <("$PY" -c '
import json, sys
w = json.loads(sys.argv[1]); v, u, e = w["rmarl_actor_policy_version"], w["rmarl_actor_unacked_chunks"], w["rmarl_actor_env_steps_total"]
print(int(v[2]), int(v[3]), int(u[3]), int(e[1] - e[0]), w["max_gap_s"])' "$w")
    ((vmin == vmax)) || fail "partition-learner: $h's weights version moved $vmin -> $vmax while the learner was cut off"
    # Collecting up to the bounds: the limiter stops the inserts, the queue fills, and then
    # no env step is made (the second half of the partition).
    half=$(window "$h" "$("$PY" -c "print($tp + $PART_S / 2)")" "$th" rmarl_actor_env_steps_total)
    dh=$("$PY" -c 'import json, sys; e = json.loads(sys.argv[1])["rmarl_actor_env_steps_total"]; print(int(e[1] - e[0]))' "$half")
    ((dh == 0)) || fail "partition-learner: $h made $dh env steps in the partition's second half (past its bounds)"
    ((maxu <= MAX_UNACKED)) || fail "partition-learner: $h held $maxu unacked chunks, over $MAX_UNACKED"
    "$PY" -c "import sys; sys.exit(0 if $gapw < 3 else 1)" || fail "partition-learner: $h's /metrics did not answer for $gapw s"
    figs+="$h kept version $vmin, +$de env steps then none, unacked <= $maxu; "
  done
  rec=""
  for _ in $(seq 1 90); do
    u=$(field 'int(s["updates"])' || true)
    if [[ -n $u ]] && ((u > u0)); then rec=$(since "$th"); break; fi
    pause 0.5
  done
  [[ -n $rec ]] || fail "partition-learner: updates did not advance within 45 s of the heal"
  # The actors take newer weights again.
  vrec=""
  for _ in $(seq 1 60); do
    v1=$(sample a1 rmarl_actor_policy_version); v2=$(sample a2 rmarl_actor_policy_version)
    if ((v1 > vmax && v2 > vmax)); then vrec=$(since "$th"); break; fi
    pause 0.5
  done
  [[ -n $vrec ]] || fail "partition-learner: the actors got no newer weights within 30 s of the heal"
  v1=$(field 'int(s["weights_version"])') || fail "no status"
  ((v1 > v0)) || fail "partition-learner: the weights version did not pass $v0"
  REC_L=$rec REC_LV=$vrec
  say "partition-learner 20 s: ok (${figs}after the heal: updates advance in $rec s, actors hold newer weights in $vrec s, version $v0 -> $v1)"
fi

# ---- Lose a host: actor-2 frozen and its link down; a replacement joins. ----
OLD_STORED=0 OLD_ACKED=0
if runs host-loss; then
  scrape replay "$T/scrapes/r0.json" || fail "the replay's /metrics did not answer"
  open0=$("$PY" -c 'import json,sys; print(int(json.load(open(sys.argv[1]))["rmarl_replay_open_insert_streams"]))' "$T/scrapes/r0.json")
  c_r=$(connections replay "${IP[a2]}"); c_l=$(connections learner "${IP[a2]}")
  ((c_r > 0 && c_l > 0)) || fail "host-loss: actor-2 has no connection to the replay ($c_r) or the learner ($c_l)"
  tf=$(now)
  kill -STOP "${PID[a2]}"
  inns sw ip link set v-a2 down
  say "host-loss: actor-2 frozen (SIGSTOP) and its link down; $c_r connections to the replay, $c_l to the learner"
  BOUND_MS=$((2 * KA_MS))
  t_r="" t_l="" t_s=""
  end=$(( $(date +%s) + 30 ))
  while (( $(date +%s) < end )) && [[ -z $t_r || -z $t_l || -z $t_s ]]; do
    el=$(since "$tf")
    [[ -z $t_r ]] && (( $(connections replay "${IP[a2]}") == 0 )) && t_r=$el
    [[ -z $t_l ]] && (( $(connections learner "${IP[a2]}") == 0 )) && t_l=$el
    if [[ -z $t_s ]] && scrape replay "$T/scrapes/r1.json"; then
      o=$("$PY" -c 'import json,sys; print(int(json.load(open(sys.argv[1]))["rmarl_replay_open_insert_streams"]))' "$T/scrapes/r1.json")
      ((o < open0)) && t_s=$el
    fi
    pause 0.25
  done
  [[ -n $t_r ]] || fail "host-loss: the replay server kept its connection to the frozen actor-2 for 30 s (keepalive ${KA_MS}+${KA_MS} ms)"
  [[ -n $t_l ]] || fail "host-loss: the learner kept its connection to the frozen actor-2 for 30 s (keepalive ${KA_MS}+${KA_MS} ms)"
  [[ -n $t_s ]] || fail "host-loss: the replay server's open Insert streams stayed at $open0 for 30 s"
  "$PY" -c "import sys; sys.exit(0 if max($t_r, $t_l, $t_s) <= $BOUND_MS / 1000 + 2 else 1)" ||
    fail "host-loss: the servers took $t_r / $t_l / $t_s s, over the keepalive bound $((BOUND_MS / 1000)) s (+2 s)"
  wait_for 20 "not act[$ID2]['alive']" "the learner still counts the frozen actor-2 as live"
  t_dead=$(since "$tf")
  # What the replay stored from the frozen incarnation (its entry until the replacement writes).
  read -r OLD_INC OLD_STORED < <(field "seq[$ID2]['incarnation'], seq[$ID2]['transitions']" | tr -d "(),'") || fail "no status"
  # The replacement: actor-2's credentials from a fresh namespace, veth and address.
  add_host a2b
  tj=$(now)
  start_actor a2b 2
  wait_for 90 "act[$ID2]['alive'] and int(act[$ID2]['policy_version']) > 0 and seq[$ID2]['incarnation'] != '$OLD_INC' and int(seq[$ID2]['chunks']) > 0" \
    "the replacement actor-2 did not rejoin (live at the learner, writing a new incarnation)"
  t_join=$(since "$tj")
  # The frozen one, thawed with its link still down, has counted every ack it will ever see:
  # its final line (SIGTERM: a flush that times out) gives them.
  kill -CONT "${PID[a2]}"
  kill -TERM "${PID[a2]}"
  say "host-loss: ok (connections closed by the replay in $t_r s, by the learner in $t_l s, replay Insert streams $open0 -> $((open0 - 1)) in $t_s s, within the keepalive bound $((BOUND_MS / 1000)) s + 2 s for polling; marked dead by the learner in $t_dead s; the replacement rejoined from ${IP[a2b]} in $t_join s)"
fi

# ---- Restart the replay server under load. ----
LOST_BOUND=0 W=0
if runs replay-restart; then
  I0=$(field 'int(r["total_inserts"])') || fail "no status"
  tw0=$(now)
  # Three checkpoint intervals of writing, then the kill: a server that restored nothing of
  # them would lose about three intervals' worth, far above the bound.
  pause $((3 * CKPT_S))
  Ipre=$(field 'int(r["total_inserts"])') || fail "no status"; twk=$(now)
  kill -KILL "${PID[replay]}"; wait "${PID[replay]}" 2>/dev/null || true
  tk=$(now)
  start_replay
  wait_for 60 "bool(r.get('restored')) and int(r['total_inserts']) > $Ipre" \
    "the actors did not write to the restarted replay server"
  t_back=$(since "$tk")
  W=$((Ipre - I0)); LOST_BOUND=$((2 * W / 3))
  ((W > 0)) || fail "replay-restart: nothing was written in the 3 intervals before the kill"
  RATE=$("$PY" -c "print(f'{$W / ($twk - $tw0):.0f}')")
  say "replay-restart: killed at >= $Ipre inserts, restored and written past them in $t_back s (loss checked at the end: bound 2/3 of the $W written in the 3 intervals before the kill = $LOST_BOUND; writing at $RATE/s)"
fi

# ---- The end: every process serving; stop the actors (flushed) and account. ----
alive replay; alive learner
hl=$(timeout 15 ip netns exec "$TAG-ctl" "$T/bin/rmarlctl" health --learner="$LEARNER" "${ADMIN[@]}" --timeout_s=5 2>&1) ||
  fail "rmarlctl health: $hl"
ACTORS=(a1 a2)
runs host-loss && ACTORS=(a1 a2b a2)
for h in "${ACTORS[@]}"; do [[ $h == a2 ]] && runs host-loss && continue; alive "$h"; done
for h in "${ACTORS[@]}"; do kill -TERM "${PID[$h]}" 2>/dev/null || true; done
for h in "${ACTORS[@]}"; do
  code=0
  # The frozen actor's flush cannot reach anyone: it ends after its 10 s flush timeout.
  for _ in $(seq 1 60); do kill -0 "${PID[$h]}" 2>/dev/null || break; pause 0.5; done
  kill -0 "${PID[$h]}" 2>/dev/null && fail "$h did not exit within 30 s of SIGTERM"
  wait "${PID[$h]}" || code=$?
  ((code == 0)) || fail "$h exited $code on SIGTERM"
done
for h in "${ACTORS[@]}"; do kill -TERM "${PID[sampler-$h]}" 2>/dev/null || true; done
status "$T/end.json" || fail "no status at the end"
I_END=$(field 'int(r["total_inserts"])' "$T/end.json")
REJ=$(field 'int(r["rejected_chunks"])' "$T/end.json")
DUP=$(field 'int(r["duplicate_chunks"])' "$T/end.json")
ACKED=0
for h in "${ACTORS[@]}"; do
  line=$(grep -E "chunks \([0-9]+ transitions\) acked" "$T/logs/$h.log" | tail -n1)
  [[ -n $line ]] || fail "$h logged no final acked count"
  read -r steps m < <(sed -E 's/.*: ([0-9]+) env steps, .*\(([0-9]+) transitions\) acked.*/\1 \2/' <<< "$line")
  if [[ $h == a2 ]] && runs host-loss; then
    OLD_ACKED=$m
  else
    # A clean stop flushes: every transition the actor made was acked, none dropped.
    [[ $line != *"not acked before exit"* ]] || fail "$h did not flush: $line"
    ((steps == m)) || fail "$h made $steps env steps but only $m transitions were acked (the writer dropped $((steps - m)))"
  fi
  ACKED=$((ACKED + m))
done
EXTRA=$((OLD_STORED - OLD_ACKED))  # Stored from the frozen host, whose acks it never saw.
((EXTRA >= 0 && EXTRA <= MAX_UNACKED * 200)) || fail "the frozen actor-2: the replay stored $OLD_STORED, it saw $OLD_ACKED acked"
LOST=$((ACKED + EXTRA - I_END))
((LOST >= 0)) || fail "the replay holds $((-LOST)) transitions more than were acked: stored twice"
((LOST <= LOST_BOUND)) || fail "$LOST acked transitions are not in the replay table (bound: $LOST_BOUND)"
# No chunk stored twice for any incarnation: chunks <= last sequence + 1.
field 'all(int(a.get("chunks", 0)) <= int(a.get("last_sequence", 0)) + 1 for a in r["actors"])' "$T/end.json" | grep -qx True ||
  fail "an actor's entry holds more chunks than sequences"
files=()
for h in "${ACTORS[@]}"; do files+=("$T/samples/$h.jsonl"); done
nv=$("${PROBE[@]}" monotone rmarl_actor_policy_version "${files[@]}") || fail "a weights version went backwards: $nv"
alive replay; alive learner
status "$T/end2.json" || fail "the servers stopped answering"
WALL=$(( $(date +%s) - START ))
say "end: ok (acked $ACKED transitions, the replay holds $I_END: lost $LOST in the restart" \
  "(bound $LOST_BOUND), $EXTRA stored but unseen by the frozen host; since the replay's last" \
  "start $DUP duplicates recognized and $REJ refused (gaps behind a rate-limited chunk," \
  "resent); every actor's env steps = its acked transitions; weights versions never" \
  "decreased over $nv samples; replay and learner serving, health: $hl)"
say "ok: wall ${WALL} s"
# The figures as one JSON line (null: that fault did not run).
"$PY" - <<PY
import json
def n(v):
    try: return float(v) if "." in v else int(v)
    except ValueError: return None
print(json.dumps({
    "wall_s": n("$WALL"),
    "updates_per_s": {"none": n("$UPS0"), "rtt50": n("${UPS1:-}"), "loss2": n("${UPS2:-}")},
    "env_steps_per_s": {"none": n("$EPS0"), "rtt50": n("${EPS1:-}"), "loss2": n("${EPS2:-}")},
    "broadcast_p50_ms": {"none": n("$P50_0"), "rtt50": n("${P50_1:-}"), "loss2": n("${P50_2:-}")},
    "broadcast_p99_ms": {"none": n("$P99_0"), "rtt50": n("${P99_1:-}"), "loss2": n("${P99_2:-}")},
    "partition_actor_first_ack_s": n("${REC_A:-}"), "partition_actor_weights_s": n("${REC_AW:-}"),
    "partition_learner_updates_s": n("${REC_L:-}"), "partition_learner_weights_s": n("${REC_LV:-}"),
    "host_loss_closed_s": {"replay": n("${t_r:-}"), "learner": n("${t_l:-}"),
                           "insert_stream": n("${t_s:-}"), "marked_dead": n("${t_dead:-}")},
    "host_loss_rejoin_s": n("${t_join:-}"),
    "replay_restart_back_s": n("${t_back:-}"),
    "acked": n("$ACKED"), "lost": n("$LOST"), "lost_bound": n("$LOST_BOUND")}, separators=(",", ":")))
PY
