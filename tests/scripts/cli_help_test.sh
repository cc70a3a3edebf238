#!/usr/bin/env bash
# Every binary's --help (and rmarlctl SUB --help) prints its usage and its own flags on stdout
# and exits 0; an unknown flag still fails with exit 1 (Abseil's parser).
set -euo pipefail
cd "$(dirname "$0")/../.."
B=${BUILD_DIR:-build}
fail() { echo "cli_help_test: $*" >&2; exit 1; }
check() {  # check "WANT_REGEX" "NOT_REGEX" cmd...: exit 0, stdout has WANT, lacks NOT
  local want=$1 not=$2; shift 2
  local out rc=0
  out=$(timeout 20 "$@" 2>/dev/null) || rc=$?
  ((rc == 0)) || fail "$* exited $rc"
  grep -Eq -- "$want" <<<"$out" || fail "$*: no '$want' in: $out"
  if [[ -n $not ]] && grep -Eq -- "$not" <<<"$out"; then fail "$*: unexpected '$not'"; fi
}
check "^usage: rmarl-replay" "" "$B/replay/rmarl-replay" --help
check "--tls_cert=" "--episodes" "$B/replay/rmarl-replay" --help
check "^usage: rmarl-learner.*--listen=127.0.0.1:50052" "" "$B/learner/rmarl-learner" --help
check "--log_every_s=10 " "" "$B/learner/rmarl-learner" --help
check "^usage: rmarl-train" "--tls_cert" "$B/learner/rmarl-train" --help
check "--episodes=0 " "" "$B/learner/rmarl-train" -h
check "^usage: rmarl-actor" "" "$B/actor/rmarl-actor" --help
check "^       rmarlctl health " "" "$B/tools/rmarlctl" --help
check "SUBCOMMAND --help" "^flags:" "$B/tools/rmarlctl" --help
check "^usage: rmarlctl status" "--episodes" "$B/tools/rmarlctl" status --help
check "--interval_s=2 " "" "$B/tools/rmarlctl" status --help
check "--episodes=1000 " "--interval_s" "$B/tools/rmarlctl" eval --help
check "--schedule=visit " "--agents=" "$B/tools/rmarlctl" robust-game --help
check "^usage: rmarlctl health" "--watch" "$B/tools/rmarlctl" health --help
check "^usage: rmarlctl policy" "--episodes" "$B/tools/rmarlctl" policy --help
check "--from_checkpoint=false " "" "$B/tools/rmarlctl" policy --help
check "--host_replay=" "" "$B/learner/rmarl-learner" --help
# --host_replay's companions without it, and --replay beside it, are refused by name (exit 2).
refused() {  # refused "WANT_REGEX" cmd...: exit 2, stderr has WANT
  local want=$1; shift
  local err rc=0
  err=$(timeout 20 "$@" 2>&1 >/dev/null) || rc=$?
  ((rc == 2)) || fail "$*: exit $rc, expected 2"
  grep -Eq -- "$want" <<<"$err" || fail "$*: no '$want' in: $err"
}
refused "--replay_port_file: only with --host_replay" "$B/learner/rmarl-learner" --replay_port_file=/tmp/x
refused "--replay: must be empty with --host_replay" "$B/learner/rmarl-learner" --host_replay=127.0.0.1:0 --replay=127.0.0.1:1
rc=0; "$B/tools/rmarlctl" status --no_such_flag >/dev/null 2>&1 || rc=$?
((rc == 1)) || fail "unknown flag: exit $rc, expected 1"
echo "cli_help_test: ok"
