#!/usr/bin/env bash
# The service executables run on jemalloc (RMARL_MALLOC=jemalloc, the default build): each one,
# started with MALLOC_CONF=stats_print:true, must print jemalloc's statistics at exit. A build
# that drops the link (glibc's malloc then serves the process) prints none and fails here.
set -euo pipefail
B=${BUILD_DIR:-build}
for exe in replay/rmarl-replay learner/rmarl-learner learner/rmarl-train actor/rmarl-actor tools/rmarlctl; do
  [[ -x $B/$exe ]] || { echo "allocator_test: $B/$exe missing" >&2; exit 1; }
  out=$(MALLOC_CONF=stats_print:true timeout 60 "$B/$exe" --help 2>&1 || true)
  grep -q "jemalloc statistics" <<<"$out" \
    || { echo "allocator_test: $exe did not run on jemalloc (no statistics at exit)" >&2; exit 1; }
done
echo "allocator_test: 5 executables on jemalloc"
