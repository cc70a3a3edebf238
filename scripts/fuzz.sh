#!/usr/bin/env bash
# Builds the libFuzzer harnesses of fuzz/ (clang-14, with AddressSanitizer and UBSan) and runs
# each one: first over its kept regression inputs (tests/data/fuzz/NAME/, every crash ever
# found), then for N executions from its seed corpus (which the harness writes itself, from
# real messages and files) and its working corpus (kept in the build folder between runs).
#   scripts/fuzz.sh [--runs N] [--only NAME[,NAME...]] [--build_dir DIR] [--summary FILE]
#   (defaults: 10000 runs, every harness, build-fuzz, DIR/fuzz-summary.json)
# Prints one line per harness (executions, crashes, corpus, seconds) and writes the summary
# (JSON) after each. Exit 1 if any harness crashed or failed an invariant; the input is
# kept in DIR/crashes/NAME/ (copy it to tests/data/fuzz/NAME/ with the fix).
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=10000 ONLY="" DIR=build-fuzz SUMMARY=""
while (($#)); do
  case $1 in
    --runs) RUNS=$2; shift 2 ;;
    --only) ONLY=$2; shift 2 ;;
    --build_dir) DIR=$2; shift 2 ;;
    --summary) SUMMARY=$2; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "fuzz.sh: unknown argument '$1' (--runs N, --only NAMES, --build_dir DIR, --summary FILE)" >&2
       exit 2 ;;
  esac
done
[[ $RUNS =~ ^[0-9]+$ ]] || { echo "fuzz.sh: --runs must be a number, got '$RUNS'" >&2; exit 2; }
CXX_BIN=$(command -v clang++-14 || command -v clang++ || true)
[[ -n $CXX_BIN ]] || { echo "fuzz.sh: clang++-14 not found (scripts/setup.sh installs it)" >&2; exit 2; }

HARNESSES=(insert_fuzz prioritized_fuzz replay_checkpoint_fuzz learner_state_fuzz config_fuzz
           robust_game_fuzz golden_fuzz weights_fuzz policy_export_fuzz)
if [[ -n $ONLY ]]; then
  IFS=, read -r -a chosen <<<"$ONLY"
  for h in "${chosen[@]}"; do
    [[ " ${HARNESSES[*]} " == *" $h "* ]] || { echo "fuzz.sh: no harness '$h' (${HARNESSES[*]})" >&2; exit 2; }
  done
  HARNESSES=("${chosen[@]}")
fi
SUMMARY=${SUMMARY:-$DIR/fuzz-summary.json}

mkdir -p "$DIR"
cmake -S . -B "$DIR" -DCMAKE_CXX_COMPILER="$CXX_BIN" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DRMARL_WITH_TORCH=OFF -DRMARL_FUZZ=ON >"$DIR/configure.log" 2>&1 \
  || { cat "$DIR/configure.log" >&2; exit 1; }
echo "fuzz.sh: building ${#HARNESSES[@]} harness(es) in $DIR"
cmake --build "$DIR" -j "${JOBS:-$(nproc)}" --target "${HARNESSES[@]}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
failed=0
json="["
echo "[]" >"$SUMMARY"
for h in "${HARNESSES[@]}"; do
  bin="$DIR/fuzz/$h"
  seeds="$DIR/seeds/$h" corpus="$DIR/corpus/$h" crashes="$DIR/crashes/$h" log="$DIR/logs/$h.log"
  rm -rf "$seeds"
  mkdir -p "$seeds" "$corpus" "$crashes" "$DIR/logs"
  RMARL_FUZZ_WRITE_SEEDS="$seeds" "$bin" >/dev/null 2>&1 \
    || { echo "fuzz.sh: $h could not write its seeds" >&2; failed=1; continue; }
  regress="tests/data/fuzz/$h"
  kept=0
  if [[ -d $regress ]] && compgen -G "$regress/*" >/dev/null; then
    kept=$(find "$regress" -type f | wc -l)
    if ! "$bin" -runs=1 "$regress"/* >"$DIR/logs/$h.regressions.log" 2>&1; then
      echo "fuzz.sh: $h fails on a kept regression input (see $DIR/logs/$h.regressions.log)" >&2
      failed=1
      continue
    fi
  fi
  start=$(date +%s.%N)
  set +e
  "$bin" -runs="$RUNS" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$crashes/" "$corpus" "$seeds" >"$log" 2>&1
  rc=$?
  set -e
  secs=$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }')
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  execs=${execs:-0}
  found=$(find "$crashes" -type f | wc -l)
  units=$(find "$corpus" -type f | wc -l)
  status=ok
  if ((rc != 0 || found > 0)); then
    status=CRASH failed=1
    echo "fuzz.sh: $h failed (exit $rc); the input is in $crashes/, the report in $log:" >&2
    grep -m5 -E "ERROR|invariant failed|runtime error|deadly signal" "$log" >&2 || tail -5 "$log" >&2
  fi
  printf 'fuzz.sh: %-24s %10s executions  %d crash(es)  corpus %5d  regressions %d  %7ss  %s\n' \
    "$h" "$execs" "$found" "$units" "$kept" "$secs" "$status"
  json+=$(printf '%s{"harness":"%s","executions":%s,"crashes":%d,"corpus":%d,"regressions":%d,"seconds":%s}' \
    "$([[ $json == "[" ]] || echo ,)" "$h" "$execs" "$found" "$units" "$kept" "$secs")
  echo "$json]" >"$SUMMARY"  # After each harness: a long run shows progress.
done
echo "fuzz.sh: summary in $SUMMARY"
exit "$failed"
