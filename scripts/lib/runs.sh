# Shared by scripts/reproduce-paper.sh, scripts/paper-tables.sh, scripts/nature-study.sh and
# bench/learn_equivalence.sh:
# training one run with rmarl-train, marking it done, evaluating a pair of runs, and the checks
# of their common flags. Source it; every function reads BUILD (the build directory).

# require_positive_ints PREFIX NAME...: exit 2 naming the flag unless each ${NAME} is > 0.
require_positive_ints() {
  local prefix=$1 v
  shift
  for v in "$@"; do
    [[ "${!v}" =~ ^[1-9][0-9]*$ ]] || { echo "$prefix: --${v,,} must be a positive integer, got '${!v}'" >&2; exit 2; }
  done
}

# require_build PREFIX: exit 2 unless BUILD (a --build flag) is a directory with rmarl-train
# and rmarlctl; then makes BUILD absolute.
require_build() {
  local b
  [[ -n "$BUILD" ]] || { echo "$1: --build is required (scripts/grid-binaries.sh COMMIT DIR)" >&2; exit 2; }
  for b in learner/rmarl-train tools/rmarlctl; do
    [[ -x "$BUILD/$b" ]] || { echo "$1: --build $BUILD has no $b" >&2; exit 2; }
  done
  BUILD=$(cd "$BUILD" && pwd)
}

# ensure_built: the binaries the scripts call, built by scripts/setup.sh if missing.
ensure_built() {
  local b
  for b in learner/rmarl-train tools/rmarlctl; do
    [[ -x "$BUILD/$b" ]] || scripts/setup.sh
  done
}

# small_budget_overrides EPISODES: learning must start within a small run (25,600
# transitions by default), so budgets under 2048 episodes start it at 1024.
small_budget_overrides() {
  if (($1 * 25 < 51200)); then
    echo ",replay.rate_limiter.min_size_to_sample=1024,algorithm.learning_starts=1024"
  fi
}

# train_run DIR EPISODES SET: trains one run into DIR (config overrides SET, comma-separated)
# unless DIR/DONE exists. A run is done when rmarl-train exited 0 and logged the whole budget;
# one stopped by a signal exits 3, gets no DONE file, and is trained again next time.
# rmarl-train runs inside DIR with checkpoint.dir "." so that the run's config.textproto and
# train.log hold no path of the machine that trained it.
# Returns 0 when done (now or before), 1 on failure; prints nothing.
train_run() {
  local dir=$1 episodes=$2 set=$3 start=$SECONDS bin
  [[ -f "$dir/DONE" ]] && return 0
  mkdir -p "$dir"
  bin=$(cd "$BUILD" && pwd)/learner/rmarl-train
  (cd "$dir" && "$bin" --set="checkpoint.dir=.,$set$(small_budget_overrides "$episodes")" \
      --episodes="$episodes" --log_every=$((episodes >= 10000 ? 1000 : (episodes >= 100 ? episodes / 10 : 1))) \
      --checkpoint_every="$episodes" --run_dir=. 2>train.log) \
    && grep -q "done: $episodes episodes," "$dir/train.log" \
    && echo "$((SECONDS - start))" > "$dir/DONE"
}

# eval_json OUT AGENTS_RUN ADVERSARIES_RUN LAMBDA EPISODES PREFIX: `rmarlctl eval --json`
# into OUT (atomically), unless OUT exists. Exits the script naming the pair on failure.
# rmarlctl runs in EVAL_BASE (default: the directory above the runs/ of AGENTS_RUN) with both
# runs' paths relative to it, so the JSON names the runs without a path of this machine.
eval_json() {
  [[ -s "$1" ]] && return 0
  mkdir -p "$(dirname "$1")"
  local base=${EVAL_BASE:-$(dirname "$(dirname "$(dirname "$2")")")} bin out agents adversaries
  bin=$(cd "$BUILD" && pwd)/tools/rmarlctl
  out=$(realpath -m "$1") agents=$(realpath -m "$2") adversaries=$(realpath -m "$3")
  (cd "$base" && "$bin" eval --agents="$(realpath -m --relative-to=. "$agents")" \
      --adversaries="$(realpath -m --relative-to=. "$adversaries")" --lambda="$4" --episodes="$5" \
      --json --progress=false > "$out.tmp") \
    || { rm -f "$out.tmp"; echo "$6: eval failed: $2 vs $3" >&2; exit 1; }
  mv "$out.tmp" "$out"
}

# run_cells LIMIT FUNC CELL...: calls `FUNC K CELL` (K from 1; CELL split into words) for every
# cell, LIMIT at a time in the background. Returns 1 if any call failed, after all have ended.
run_cells() {
  local limit=$1 func=$2 failed=0 k=0 cell
  shift 2
  for cell in "$@"; do
    k=$((k + 1))
    while (($(jobs -rp | wc -l) >= limit)); do wait -n || failed=1; done
    # shellcheck disable=SC2086
    "$func" "$k" $cell &
  done
  while (($(jobs -rp | wc -l) > 0)); do wait -n || failed=1; done
  return "$failed"
}
