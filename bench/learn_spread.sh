#!/usr/bin/env bash
# The learning benchmark of issue 4 (not a CI test: ~5 minutes of one core per run).
#   1. MADDPG on simple_spread, lambda = 0, openai-tf preset, seeds 1 2 3, 60,000 episodes.
#   2. R-MADDPG and MADDPG at lambda = 2, seeds 1 2 3 each.
# Runs JOBS trainings at a time (default 2), writes every run's metrics.csv under OUT (default
# runs/learn_spread), then summary.csv (with each run's time to a team return of QUALITY,
# default -469) and learning_curves.png (gnuplot). SET: more config overrides for every run,
# e.g. SET=learner.parallel_agents=false (rmarl-train turns agent-parallel rounds on where the
# machine has 2 cores; with JOBS=2 the two runs then share the cores). ONLY: a regex of the
# run names to run (e.g. ONLY=maddpg_lambda0 for the time-to-quality cell alone); BUILD_DIR
# (default build) picks the rmarl-train binary, e.g. a before-change build.
# usage: [JOBS=2] [SET=a=b,...] [QUALITY=-469] [ONLY=regex] [BUILD_DIR=build]
#        bench/learn_spread.sh [OUT] [EPISODES]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-runs/learn_spread}
EPISODES=${2:-60000}
JOBS=${JOBS:-2} QUALITY=${QUALITY:--469} SET=${SET:+,$SET}
ONLY=${ONLY:-.}
TRAIN=${BUILD_DIR:-build}/learner/rmarl-train
[[ -x $TRAIN ]] || { echo "build first: scripts/setup.sh" >&2; exit 1; }
mkdir -p "$OUT"
runs=()
for seed in 1 2 3; do runs+=("maddpg_lambda0_seed$seed MADDPG 0 $seed"); done
for seed in 1 2 3; do
  runs+=("rmaddpg_lambda2_seed$seed RMADDPG 2 $seed" "maddpg_lambda2_seed$seed MADDPG 2 $seed")
done
chosen=()
for r in "${runs[@]}"; do [[ ${r%% *} =~ $ONLY ]] && chosen+=("$r"); done
((${#chosen[@]})) || { echo "learn_spread: ONLY=$ONLY matches no run" >&2; exit 2; }
runs=("${chosen[@]}")
run_one() {
  local name=$1 algo=$2 lambda=$3 seed=$4
  "$TRAIN" --config=deploy/configs/simple_spread.textproto --episodes="$EPISODES" \
    --set="seed=$seed,env.reward_uncertainty.lambda=$lambda,algorithm.agents=$algo,algorithm.adversaries=$algo$SET" \
    --run_dir="$OUT/$name" --log_every=1000 > "$OUT/$name.log" 2>&1
  echo "finished $name: $(tail -1 "$OUT/$name.log")"
}
active=0
for r in "${runs[@]}"; do
  # shellcheck disable=SC2086
  run_one $r &
  active=$((active + 1))
  if ((active >= JOBS)); then wait -n; active=$((active - 1)); fi
done
wait
{
  echo "run,episodes,final_window_agents_true_return,final_window_agents_noisy_return,best_window_agents_true_return,wall_s,episodes_to_quality,wall_s_to_quality"
  for r in "${runs[@]}"; do
    set -- $r
    # Time to quality: the first 1000-episode window whose true team return is >= QUALITY.
    awk -F, -v name="$1" -v q="$QUALITY" 'NR > 1 { last = $7; noisy = $8; if (best == "" || $7 > best) best = $7; ep = $1; wall = $4
        if (qe == "" && $7 >= q) { qe = $1; qw = $4 } }
      END { printf "%s,%d,%.2f,%.2f,%.2f,%.1f,%s,%s\n", name, ep, last, noisy, best, wall, qe == "" ? "-" : qe, qw == "" ? "-" : qw }' "$OUT/$1/metrics.csv"
  done
} > "$OUT/summary.csv"
cat "$OUT/summary.csv"
if [[ $ONLY == . ]] && command -v gnuplot > /dev/null; then  # The plots want every run.
  gnuplot <<GNUPLOT
set terminal pngcairo size 1400,500 noenhanced font ",10"
set output "$OUT/learning_curves.png"
set datafile separator ","
set key bottom right
set grid
set multiplot layout 1,2
set title "simple_spread, lambda = 0: MADDPG (true team return per episode, 1000-episode windows)"
set xlabel "episodes"; set ylabel "sum over agents of the 25-step return"
plot for [s=1:3] "$OUT/maddpg_lambda0_seed".s."/metrics.csv" using 1:7 with lines title "MADDPG seed ".s, \
     -460 with lines dashtype 2 lc rgb "black" title "peer MADDPG at 38k episodes (-460)"
set title "simple_spread, lambda = 2: true team return"
plot for [s=1:3] "$OUT/rmaddpg_lambda2_seed".s."/metrics.csv" using 1:7 with lines lc rgb "red" title "R-MADDPG seed ".s, \
     for [s=1:3] "$OUT/maddpg_lambda2_seed".s."/metrics.csv" using 1:7 with lines lc rgb "blue" title "MADDPG seed ".s
unset multiplot
GNUPLOT
  echo "plot: $OUT/learning_curves.png"
fi
