#!/usr/bin/env bash
# Installs what is missing, builds, checks the locking annotations with clang
# (scripts/thread-safety-check.sh), and runs the whole test suite (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/thread-safety-check.sh "${TSA_BUILD_DIR:-build-tsa}"
BUILD_DIR=${BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${JOBS:-$(nproc)}" --timeout 300
