#!/usr/bin/env bash
# Installs what is missing, builds, checks the locking annotations with clang
# (scripts/thread-safety-check.sh), runs every fuzz harness briefly (scripts/fuzz.sh, its kept
# crash inputs first; FUZZ_RUNS executions each, 0 skips it), runs the whole test suite and,
# as root, the compose cluster test (scripts/compose-test.sh --fast; COMPOSE_TEST=0 skips it).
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
