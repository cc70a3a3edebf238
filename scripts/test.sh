#!/usr/bin/env bash
# Installs what is missing, builds, checks the locking annotations with clang
# (scripts/thread-safety-check.sh), runs every fuzz harness briefly (scripts/fuzz.sh, its kept
# crash inputs first; FUZZ_RUNS executions each, 0 skips it) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/thread-safety-check.sh "${TSA_BUILD_DIR:-build-tsa}"
if [[ ${FUZZ_RUNS:-2000} != 0 ]]; then
  scripts/fuzz.sh --runs "${FUZZ_RUNS:-2000}" --build_dir "${FUZZ_BUILD_DIR:-build-fuzz}"
fi
BUILD_DIR=${BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${JOBS:-$(nproc)}" --timeout 300
