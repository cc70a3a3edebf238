#!/usr/bin/env bash
# End-to-end test of the shipped deploy files: builds the image, runs deploy/docker-compose.yml
# (replay, learner, two actors) and checks it with rmarlctl from the host. Needs root (Debian's
# docker.io runs as root); installs docker.io, debootstrap, docker-compose and python3-yaml if
# missing.
#
#   scripts/compose-test.sh [--fast] [--keep_image]
#
#   --fast        the image from binaries already built on this host (BUILD_DIR, default build;
#                 same Debian release): the runtime stage of deploy/docker/Dockerfile with the
#                 binaries copied in, instead of compiling inside the build stage
#   --keep_image  leave the project's image in the test's image store (a rebuild then reuses
#                 its layers); by default it is removed with everything else
#
# Isolation: its own dockerd (own socket, data root and exec root) with no bridge, no iptables,
# no forwarding, no masquerading and the vfs storage driver, so it creates no network and
# touches no other Docker. Every service runs with network_mode: host and listens on 127.0.0.1
# only (deploy/test/compose_hostnet.py derives that file from the shipped one), so every packet
# stays on loopback. The base image is `debootstrap --variant=minbase bookworm` imported as
# debian:bookworm (no registry is reachable) and cached in RMARL_COMPOSE_CACHE (default
# /var/cache/rmarl-compose-test) across runs; everything else it creates (containers, volumes,
# the project's image, the daemon) is removed at the end, also when a check fails (a trap).
#
# Checks: updates advance, both actors are live and get weights; the containers run as uid
# 10001 and the named volumes hold the checkpoints; `stop` then `up` restores the replay's size
# and the learner's updates and versions keep increasing; a SIGKILL of an actor's process
# brings it back by the restart policy with the latest weights; a SIGKILL of the replay server
# while the actors write loses no acked transition beyond one checkpoint interval, and the
# actors reconnect and resend (the replay's insert count against the actors' acked count).
# Prints the image size, the rates inside compose and the wall time, and a JSON line.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
FAST=0 KEEP_IMAGE=0
usage() { awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; }
while (($#)); do
  case "$1" in
    --fast) FAST=1; shift ;;
    --keep_image) KEEP_IMAGE=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "compose-test: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ $(id -u) -eq 0 ]] || { echo "compose-test: run as root (Debian's docker.io runs as root)" >&2; exit 2; }
START=$(date +%s)
BUILD=$(cd "${BUILD_DIR:-build}" 2>/dev/null && pwd || echo "")
CACHE=${RMARL_COMPOSE_CACHE:-/var/cache/rmarl-compose-test}
MIRROR=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
IMAGE=rmarl:compose-test
PROJECT=rmarlcomposetest
say() { echo "compose-test: $*"; }

# ---- Packages (their services must not start: policy-rc.d 101 while installing). ----
missing=()
for p in docker.io debootstrap docker-compose python3-yaml; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  say "installing ${missing[*]}"
  guard=0
  if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d
    guard=1
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  ((guard)) && rm -f /usr/sbin/policy-rc.d
fi
DOCKER=/usr/bin/docker  # Debian's client, the daemon's version (not another in PATH).
for port in 50051 50052 50061 50062; do
  if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
    echo "compose-test: port $port on 127.0.0.1 is in use; the compose services need it" >&2
    exit 1
  fi
done

# ---- Its own daemon, and the trap that removes everything. ----
T=$(mktemp -d /tmp/rmarl_compose_test.XXXXXX)
mkdir -p "$CACHE/docker" "$T/exec"
export DOCKER_HOST="unix://$T/docker.sock"
cat > "$T/daemon.json" <<JSON
{"bridge": "none", "iptables": false, "ip-forward": false, "ip-masq": false,
 "storage-driver": "vfs", "data-root": "$CACHE/docker", "exec-root": "$T/exec",
 "pidfile": "$T/docker.pid", "hosts": ["$DOCKER_HOST"]}
JSON
DOCKERD_PID=""
COMPOSE=(docker-compose -p "$PROJECT" -f "$T/compose.yml")
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [[ -n "$DOCKERD_PID" ]] && kill -0 "$DOCKERD_PID" 2>/dev/null; then
    if [[ -s "$T/compose.yml" ]]; then
      timeout 120 "${COMPOSE[@]}" down -v --remove-orphans >/dev/null 2>&1 || true
    fi
    # Anything of the project's left (a failed down), then the image unless kept.
    ids=$($DOCKER ps -aq --filter "label=com.docker.compose.project=$PROJECT" 2>/dev/null || true)
    [[ -n "$ids" ]] && $DOCKER rm -f $ids >/dev/null 2>&1
    vols=$($DOCKER volume ls -q --filter "label=com.docker.compose.project=$PROJECT" 2>/dev/null || true)
    [[ -n "$vols" ]] && $DOCKER volume rm -f $vols >/dev/null 2>&1
    ((KEEP_IMAGE)) || $DOCKER rmi -f "$IMAGE" >/dev/null 2>&1 || true
    $DOCKER image prune -f >/dev/null 2>&1 || true
    kill -TERM "$DOCKERD_PID" 2>/dev/null || true
    for _ in $(seq 1 300); do kill -0 "$DOCKERD_PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$DOCKERD_PID" 2>/dev/null || true
    wait "$DOCKERD_PID" 2>/dev/null || true
  fi
  # containerd-shims of a daemon that died hard, and the daemon's mounts under its exec root.
  pkill -f "containerd-shim.*$T/exec" 2>/dev/null || true
  awk -v t="$T/" 'index($2, t) == 1 {print $2}' /proc/mounts | sort -r | xargs -r -n1 umount -l 2>/dev/null || true
  if ((rc != 0)); then
    say "FAILED (exit $rc); logs:"
    tail -n 30 "$T/dockerd.log" 2>/dev/null | sed 's/^/  dockerd: /' >&2 || true
    for f in "$T"/logs-*.txt; do [[ -e $f ]] && tail -n 15 "$f" | sed "s|^|  $(basename "$f"): |" >&2; done
  fi
  rm -rf "$T"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "compose-test: FAIL: $*" >&2; "${COMPOSE[@]}" logs --no-color --tail=40 > "$T/logs-compose.txt" 2>&1 || true; exit 1; }

dockerd --config-file "$T/daemon.json" >"$T/dockerd.log" 2>&1 &
DOCKERD_PID=$!
for _ in $(seq 1 300); do $DOCKER info >/dev/null 2>&1 && break; sleep 0.2; done
$DOCKER info >/dev/null 2>&1 || { tail -n 20 "$T/dockerd.log" >&2; fail "dockerd did not start"; }
say "dockerd $($DOCKER version -f '{{.Server.Version}}') on $DOCKER_HOST, data root $CACHE/docker"

# ---- The base image (cached) and the project's image. ----
if ! $DOCKER image inspect debian:bookworm >/dev/null 2>&1; then
  t0=$(date +%s)
  if [[ ! -s "$CACHE/bookworm-minbase.tar" ]]; then
    say "debootstrap --variant=minbase bookworm (once; cached in $CACHE)"
    rm -rf "$CACHE/rootfs"
    debootstrap --variant=minbase bookworm "$CACHE/rootfs" "$MIRROR" >"$T/debootstrap.log" 2>&1 \
      || { tail -n 20 "$T/debootstrap.log" >&2; fail "debootstrap failed"; }
    tar -C "$CACHE/rootfs" -c . > "$CACHE/bookworm-minbase.tar.tmp"
    mv "$CACHE/bookworm-minbase.tar.tmp" "$CACHE/bookworm-minbase.tar"
    rm -rf "$CACHE/rootfs"
  fi
  $DOCKER import "$CACHE/bookworm-minbase.tar" debian:bookworm >/dev/null
  say "base image debian:bookworm imported in $(( $(date +%s) - t0 )) s"
fi

t0=$(date +%s)
if ((FAST)); then
  [[ -n "$BUILD" ]] || fail "--fast needs the host build (BUILD_DIR, default build)"
  CTX="$T/context"
  mkdir -p "$CTX/out/bin" "$CTX/deploy"
  for b in replay/rmarl-replay learner/rmarl-learner actor/rmarl-actor tools/rmarlctl; do
    [[ -x "$BUILD/$b" ]] || fail "--fast: $BUILD/$b is not built"
    strip --strip-unneeded -o "$CTX/out/bin/$(basename "$b")" "$BUILD/$b"
  done
  sh deploy/docker/collect-runtime.sh "$CTX/out/runtime" "$CTX"/out/bin/* >/dev/null
  cp -r deploy/configs "$CTX/deploy/configs"
  # The Dockerfile's runtime stage (from its last FROM), copying from the context instead.
  awk '/^FROM /{n++} {lines[NR]=$0; from[NR]=n} END {for (i=1;i<=NR;i++) if (from[i]==n) print lines[i]}' \
      deploy/docker/Dockerfile | sed 's|^COPY --from=build /out/|COPY out/|; s| /out/| out/|g' > "$CTX/Dockerfile"
  grep -q '^COPY out/' "$CTX/Dockerfile" || fail "--fast: the Dockerfile's runtime stage has no COPY --from=build"
  say "building $IMAGE from the host's binaries (--fast)"
  $DOCKER build --network host -t "$IMAGE" "$CTX" >"$T/build.log" 2>&1 \
    || { tail -n 30 "$T/build.log" >&2; fail "docker build (--fast) failed"; }
else
  say "building $IMAGE from deploy/docker/Dockerfile (compiles inside; long on 2 cores)"
  $DOCKER build --network host -f deploy/docker/Dockerfile -t "$IMAGE" . >"$T/build.log" 2>&1 \
    || { tail -n 30 "$T/build.log" >&2; fail "docker build failed"; }
fi
BUILD_S=$(( $(date +%s) - t0 ))
IMAGE_BYTES=$($DOCKER image inspect -f '{{.Size}}' "$IMAGE")
say "image built in ${BUILD_S} s, $(( IMAGE_BYTES / 1000000 )) MB"

# ---- Credentials, configs, the host-network compose file. ----
scripts/make-certs.sh "$T/credentials" --actors 2 >/dev/null
# Compose (without swarm) bind-mounts secret files as they are: the image's user must read them.
chown -R 10001:10001 "$T/credentials"
mkdir -p "$T/configs"
# A 10 s replay checkpoint interval, so the kill test waits seconds, not the shipped 300 s.
CKPT_S=10
sed "s/checkpoint_interval_s: [0-9]*/checkpoint_interval_s: $CKPT_S/" \
  deploy/configs/simple_spread.textproto > "$T/configs/simple_spread.textproto"
grep -q "checkpoint_interval_s: $CKPT_S" "$T/configs/simple_spread.textproto" \
  || fail "the shipped config has no replay.checkpoint_interval_s to shorten"
/usr/bin/python3 deploy/test/compose_hostnet.py --in deploy/docker-compose.yml --out "$T/compose.yml" \
  --image "$IMAGE" --credentials "$T/credentials" --configs "$T/configs"
"${COMPOSE[@]}" config -q || fail "the derived compose file does not validate"

CTL=("$T/rmarlctl")
if ((FAST)); then cp "$BUILD/tools/rmarlctl" "$T/rmarlctl"; else
  # rmarlctl from the image itself, run on the host network (the host may have no build).
  $DOCKER create --name "${PROJECT}_ctl" "$IMAGE" >/dev/null
  $DOCKER cp "${PROJECT}_ctl:/usr/local/bin/rmarlctl" "$T/rmarlctl" 2>/dev/null \
    || fail "no rmarlctl in the image"
  $DOCKER rm "${PROJECT}_ctl" >/dev/null
fi
ADMIN=(--tls_ca="$T/credentials/ca.pem" --tls_cert="$T/credentials/admin.pem"
       --tls_key="$T/credentials/admin.key" --token_file="$T/credentials/admin.token")
# The status as JSON ({"status":..., "replay":...}); empty if the learner does not answer.
status_json() {
  "${CTL[@]}" status --learner=127.0.0.1:50052 --replay=127.0.0.1:50051 "${ADMIN[@]}" \
    --json --timeout_s=5 2>/dev/null | head -n1 || true
}
# field_once EXPR: a Python expression over s (status) and r (replay info) of the current
# status; fails when the learner does not answer.
field_once() {
  status_json | python3 -c '
import json, sys
line = sys.stdin.readline()
if not line.strip(): sys.exit(1)
j = json.loads(line); s, r = j["status"], j.get("replay") or {}
print(eval(sys.argv[1]))' "$1" 2>/dev/null
}
# field EXPR: the same, asked until the learner answers (a loaded machine can miss one 5 s
# deadline; an unanswered status must fail the test by name, not end it without a word).
field() {
  local v
  for _ in $(seq 1 30); do
    if v=$(field_once "$1"); then echo "$v"; return 0; fi
    sleep 1
  done
  fail "no status from the learner for 30 s (reading $1)"
}
# wait_for SECONDS EXPR what: until EXPR is True (bounded).
wait_for() {
  local end=$(( $(date +%s) + $1 ))
  while (( $(date +%s) < end )); do
    [[ $(field_once "$2" || true) == True ]] && return 0
    # A service that keeps failing (restart: on-failure) will not get there: say so now.
    for c in $("${COMPOSE[@]}" ps -q); do
      (( $($DOCKER inspect -f '{{.RestartCount}}' "$c") > RESTARTS_OK )) \
        && fail "$($DOCKER inspect -f '{{.Name}}' "$c") keeps restarting"
    done
    sleep 2
  done
  fail "$3 (not within $1 s: $2)"
}
cid() { "${COMPOSE[@]}" ps -q "$1"; }
# crash SERVICE: SIGKILL to the service's binary from the host, as the OOM killer or a fault
# would end it. (`docker kill` is a manual stop to Docker's restart manager, which then never
# restarts the container, whatever the policy; a crash is what the policy is for.)
crash() {
  local c pid child
  c=$(cid "$1")
  pid=$($DOCKER inspect -f '{{.State.Pid}}' "$c")
  child=$(cat "/proc/$pid/task/$pid/children" 2>/dev/null | awk '{print $1}')
  # With init: true, PID 1 is docker-init and the binary its child.
  kill -KILL "${child:-$pid}"
}
# wait_restarted SERVICE COUNT SECONDS: until the container runs again after COUNT restarts.
wait_restarted() {
  local c end
  c=$(cid "$1")
  end=$(( $(date +%s) + $3 ))
  while (( $(date +%s) < end )); do
    [[ $($DOCKER inspect -f '{{.RestartCount}} {{.State.Running}}' "$c") == "$(($2 + 1)) true" ]] && return 0
    sleep 1
  done
  fail "$1 was not restarted after a SIGKILL (restart: on-failure): $($DOCKER inspect -f '{{.State.Status}} exit {{.State.ExitCode}} restarts {{.RestartCount}}' "$c")"
}
RESTARTS_OK=2  # Restarts a container may have before wait_for gives up (the kill tests add 1).

# ---- 1. Up: updates advance, both actors live with weights. ----
"${COMPOSE[@]}" up -d >"$T/up.log" 2>&1 || { cat "$T/up.log" >&2; fail "docker-compose up failed"; }
say "compose up: $("${COMPOSE[@]}" ps --services | tr '\n' ' ')"
wait_for 240 'int(s.get("updates", 0)) > 0 and s.get("live_actors", 0) == 2' \
  "training did not start with 2 live actors"
wait_for 120 'all(int(a.get("policy_version", 0)) > 1 for a in s["actors"]) and len(s["actors"]) == 2' \
  "weights did not reach both actors"
u0=$(field 'int(s["updates"])'); e0=$(field 'int(s["env_steps"])'); t0=$(date +%s.%N)
sleep 30
u1=$(field 'int(s["updates"])'); e1=$(field 'int(s["env_steps"])'); t1=$(date +%s.%N)
read -r UPS EPS < <(python3 -c "d=$t1-$t0; print(f'{($u1-$u0)/d:.2f} {($e1-$e0)/d:.0f}')")
((u1 > u0)) || fail "updates did not advance ($u0 -> $u1)"
say "1. training: $UPS updates/s, $EPS env steps/s; both actors live with weights"

# ---- 2. The unprivileged user and the checkpoints in the named volumes. ----
for svc in replay learner actor-1 actor-2; do
  uid=$($DOCKER exec "$(cid "$svc")" sh -c 'id -u')
  [[ $uid == 10001 ]] || fail "$svc runs as uid $uid, not 10001"
  pid1=$($DOCKER exec "$(cid "$svc")" sh -c 'cat /proc/1/cmdline | tr "\0" " "')
  [[ $pid1 == *docker-init* || $pid1 == *rmarl* ]] || fail "$svc: PID 1 is '$pid1'"
done
say "2. every container runs as uid 10001"

# ---- 3. stop / up: the replay's size and the learner's updates restored, versions go on. ----
size0=$(field 'int(r["size"])'); upd0=$(field 'int(s["updates"])'); ver0=$(field 'int(s["weights_version"])')
t_stop=$(date +%s)
"${COMPOSE[@]}" stop >"$T/stop.log" 2>&1 || fail "docker-compose stop failed"
STOP_S=$(( $(date +%s) - t_stop ))
for svc in replay learner actor-1 actor-2; do
  code=$($DOCKER inspect -f '{{.State.ExitCode}}' "$(cid "$svc")")
  [[ $code == 0 ]] || fail "$svc exited $code on stop (SIGTERM should end it cleanly)"
done
# The volumes, read with the image itself (no shell into a stopped container).
ls_vol() { $DOCKER run --rm --network none -v "${PROJECT}_$1:/data:ro" "$IMAGE" sh -c "ls $2"; }
ls_vol replay-data /data/replay | grep -q . || fail "the replay-data volume holds no checkpoint"
ls_vol learner-data /data/learner | grep -q "learner_state.pb" || fail "the learner-data volume holds no learner_state.pb"
"${COMPOSE[@]}" up -d >>"$T/up.log" 2>&1 || fail "docker-compose up after stop failed"
wait_for 180 "bool(r.get('restored')) and int(r['size']) >= $size0 and int(s['updates']) >= $upd0" \
  "after stop/up the replay size ($size0) or the learner's updates ($upd0) were not restored"
wait_for 180 "int(s['weights_version']) > $ver0 and s.get('live_actors', 0) == 2" \
  "after stop/up the weights version did not pass $ver0"
say "3. stop (${STOP_S} s, every exit code 0) and up: replay size >= $size0, updates >= $upd0, versions past $ver0"

# ---- 4. SIGKILL of an actor: back by the restart policy, with the latest weights. ----
restarts0=$($DOCKER inspect -f '{{.RestartCount}}' "$(cid actor-1)")
crash actor-1
wait_restarted actor-1 "$restarts0" 60
# actor-1's id: its token's name's (base/stable_hash.h: FNV-1a 64, 47 bits, odd).
ACTOR1_ID=$(/usr/bin/python3 -c '
h = 0xcbf29ce484222325
for b in b"actor-1":
    h = ((h ^ b) * 0x100000001b3) % 2**64
print((h & 0x7fffffffffff) | 1)')
wait_for 120 'any(int(a["actor_id"]) == '"$ACTOR1_ID"' and a["alive"] and int(a["policy_version"]) >= int(s["weights_version"]) - 2 for a in s["actors"])' \
  "actor-1 did not rejoin with the latest weights"
say "4. actor-1 SIGKILLed, restarted by its restart policy, rejoined with the latest weights"

# ---- 5. SIGKILL of the replay server: acked transitions lost <= one checkpoint interval. ----
"${COMPOSE[@]}" stop actor-1 actor-2 >>"$T/stop.log" 2>&1 || fail "stopping the actors failed"
I0=$(field 'int(r["total_inserts"])')
"${COMPOSE[@]}" start actor-1 actor-2 >>"$T/up.log" 2>&1 || fail "starting the actors failed"
tw0=$(date +%s.%N)
wait_for 60 "int(r['total_inserts']) > $I0" "the restarted actors wrote nothing"
# Three checkpoint intervals of writing, then the kill: a replay server that restored nothing
# written since I0 would lose about three intervals' worth, far above the bound below.
sleep $(( 3 * CKPT_S ))
Ipre=$(field 'int(r["total_inserts"])'); twk=$(date +%s.%N)
rr0=$($DOCKER inspect -f '{{.RestartCount}}' "$(cid replay)")
crash replay
wait_restarted replay "$rr0" 90
wait_for 120 "bool(r.get('restored')) and int(r['total_inserts']) > $Ipre" \
  "the actors did not write to the restarted replay server"
sleep 10
"${COMPOSE[@]}" stop actor-1 actor-2 >>"$T/stop.log" 2>&1 || fail "stopping the actors failed"
I1=$(field 'int(r["total_inserts"])')
# Each actor's last line: "... N chunks (M transitions) acked (R resent, C reconnects) ...".
ACKED=0
for a in actor-1 actor-2; do
  line=$($DOCKER logs "$(cid "$a")" 2>&1 | grep -E "chunks \([0-9]+ transitions\) acked" | tail -n1)
  [[ -n "$line" ]] || fail "$a logged no final acked count"
  read -r m rc < <(sed -E 's/.*\(([0-9]+) transitions\) acked \(([0-9]+) resent, ([0-9]+) reconnects\).*/\1 \3/' <<< "$line")
  ((rc >= 1)) || fail "$a did not reconnect after the replay server's restart: $line"
  ACKED=$((ACKED + m))
done
# The bound is in transitions, not seconds: of the W = Ipre - I0 written over the three
# checkpoint intervals before the kill, a replay server that restores a checkpoint at most one
# interval old loses about W / 3 (plus the moments between reading Ipre and the kill), one
# that restored nothing of them all W. Two thirds of W lies generously between the two. The
# write rate is printed as a figure only.
read -r LOST BOUND RATE < <(python3 -c "
rate = ($Ipre - $I0) / max(1e-9, $twk - $tw0)
print($ACKED - ($I1 - $I0), 2 * ($Ipre - $I0) // 3, f'{rate:.0f}')")
say "5. replay SIGKILLed: actors acked $ACKED transitions, the replay holds $((I1 - I0)) of them;" \
  "lost $LOST (bound: 2/3 of the $((Ipre - I0)) written in the 3 intervals before the kill =" \
  "$BOUND; writing at $RATE/s)"
((Ipre > I0)) || fail "the actors wrote nothing in the three intervals before the kill"
((LOST >= 0)) || fail "the replay counted $((-LOST)) more transitions than the actors had acked"
((LOST <= BOUND)) || fail "lost $LOST acked transitions, more than the bound $BOUND" \
  "(one checkpoint interval's worth is about $(( (Ipre - I0) / 3 )))"

# The learner's compose healthcheck (rmarlctl health with its own credential) passes.
hs=$($DOCKER inspect -f '{{.State.Health.Status}}' "$(cid learner)")
[[ $hs == healthy ]] || fail "the learner's healthcheck says '$hs'"
say "6. the learner's healthcheck: $hs"

# ---- Down (the trap removes the rest) and the figures. ----
"${COMPOSE[@]}" down -v >/dev/null 2>&1 || fail "docker-compose down -v failed"
left=$($DOCKER ps -aq --filter "label=com.docker.compose.project=$PROJECT" | wc -l)
vleft=$($DOCKER volume ls -q --filter "label=com.docker.compose.project=$PROJECT" | wc -l)
nets=$($DOCKER network ls --format '{{.Name}}' | grep -v -x -e host -e none || true)
((left == 0 && vleft == 0)) || fail "down -v left $left containers and $vleft volumes"
[[ -z "$nets" ]] || fail "networks were created: $nets"
WALL=$(( $(date +%s) - START ))
say "ok: $( ((FAST)) && echo fast || echo full ) variant, wall ${WALL} s (image build ${BUILD_S} s), image $(( IMAGE_BYTES / 1000000 )) MB, $UPS updates/s, $EPS env steps/s"
printf '{"variant":"%s","wall_s":%d,"image_build_s":%d,"image_bytes":%d,"updates_per_s":%s,"env_steps_per_s":%s,"stop_s":%d,"acked":%d,"lost":%d,"lost_bound":%d}\n' \
  "$( ((FAST)) && echo fast || echo full )" "$WALL" "$BUILD_S" "$IMAGE_BYTES" "$UPS" "$EPS" "$STOP_S" "$ACKED" "$LOST" "$BOUND"
