#!/usr/bin/env bash
# Installs the Debian (bookworm) packages rmarl needs, skipping those already present, then
# configures and builds into build/. Idempotent. Usage: scripts/setup.sh [--no-build]
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ccache pkg-config
  clang-14  # scripts/thread-safety-check.sh: the locking annotations, checked.
  libclang-rt-14-dev  # scripts/fuzz.sh: libFuzzer and the sanitizers' runtimes for clang-14.
  libeigen3-dev libabsl-dev libspdlog-dev nlohmann-json3-dev zlib1g-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc
  libssl-dev openssl  # Token digests (libcrypto); scripts/make-certs.sh (the openssl CLI).
  libtorch-dev libopenblas0-openmp
  libjemalloc-dev  # The executables' allocator (RMARL_MALLOC in CMakeLists.txt).
  libgtest-dev libgmock-dev libbenchmark-dev
  docker-compose python3-yaml  # The deploy check: `docker-compose config`, k8s YAML parse.
  python3 gnuplot-nox          # reproduce-paper.sh: tables and plots.
  libcpp-httplib-dev libjs-chart.js  # the tests' HTTP client; Chart.js for the dashboard (served from its path).
  prometheus chromium  # Tests: a real Prometheus scrape and a headless browser on the dashboard.
  pybind11-dev python3-dev python3-numpy python3-pytest  # The Python module and its tests.
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  # The tests start their own Prometheus on loopback: the package's system service must not
  # start (it would listen on every interface). policy-rc.d 101 = "do not start services".
  guard=0
  if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
    $SUDO chmod +x /usr/sbin/policy-rc.d
    guard=1
  fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  ((guard)) && $SUDO rm -f /usr/sbin/policy-rc.d
else
  echo "setup: all ${#PACKAGES[@]} packages present"
fi

[[ "${1:-}" == "--no-build" ]] && exit 0
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}"
cmake --build "$BUILD_DIR" -j "$JOBS"
