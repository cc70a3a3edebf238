#!/usr/bin/env bash
# Installs what is missing, builds, checks the locking annotations with clang
# (scripts/thread-safety-check.sh), runs every fuzz harness briefly (scripts/fuzz.sh, its kept
# crash inputs first; FUZZ_RUNS executions each, 0 skips it), runs the whole test suite and,
# as root, the compose cluster test (scripts/compose-test.sh --fast; COMPOSE_TEST=0 skips it)
# and the network-fault test (scripts/netfault-test.sh; NETFAULT_TEST=0 skips it).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/thread-safety-check.sh "${TSA_BUILD_DIR:-build-tsa}"
if [[ ${FUZZ_RUNS:-2000} != 0 ]]; then
  scripts/fuzz.sh --runs "${FUZZ_RUNS:-2000}" --build_dir "${FUZZ_BUILD_DIR:-build-fuzz}"
fi
BUILD_DIR=${BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${JOBS:-$(nproc)}" --timeout 300
# The compose cluster for real (scripts/compose-test.sh --fast: the image from build/'s
# binaries, its own dockerd, loopback only; about 4 minutes). Debian's docker.io runs as root:
# without root it cannot run here, and says so. COMPOSE_TEST=0 leaves it out.
if [[ ${COMPOSE_TEST:-1} != 0 ]]; then
  if [[ $(id -u) -eq 0 ]]; then
    BUILD_DIR=$BUILD_DIR scripts/compose-test.sh --fast
  else
    echo "test: scripts/compose-test.sh --fast not run: it needs root (Debian's docker.io)" >&2
  fi
fi
# A cluster across network namespaces with the network failing under it (scripts/
# netfault-test.sh: delay, loss and reordering, partitions, a lost host, a replay restart;
# about 3 minutes, at most 6). Namespaces, veth pairs and iptables need root: without it, it
# cannot run here, and says so. Then --check_cleanup: a run killed by SIGTERM mid-fault (an
# actor frozen, its link down) must leave no namespace, link, process or /etc/netns dir
# (about a minute more). NETFAULT_TEST=0 leaves both out.
if [[ ${NETFAULT_TEST:-1} != 0 ]]; then
  if [[ $(id -u) -eq 0 ]]; then
    BUILD_DIR=$BUILD_DIR scripts/netfault-test.sh
    BUILD_DIR=$BUILD_DIR scripts/netfault-test.sh --check_cleanup
  else
    echo "test: scripts/netfault-test.sh skipped: it needs root (network namespaces, veth pairs, iptables)" >&2
  fi
fi
