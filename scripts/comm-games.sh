#!/usr/bin/env bash
# The communication games' learning runs: MADDPG on cooperative communication
# (simple_speaker_listener) and covert communication (simple_crypto) at lambda 0, and
# R-MADDPG beside MADDPG on cooperative communication at lambda 2; seeds 201-203, 60,000
# episodes, the default configuration (openai-tf preset). Each run is then evaluated on itself
# (1,000 episodes, deterministic actions) and scripts/comm_games_report.py writes the learning
# curves and the final metrics into OUT/README.md.
#
#   scripts/comm-games.sh --build BUILD_DIR [--out DIR] [--jobs 1] [--episodes 60000]
#       [--train_only | --eval_only]
#
# Resumable: runs with DONE and evaluations already written are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=results/2026-12-21-comm-games BUILD="" JOBS=1 EPISODES=60000 TRAIN=1 EVAL=1
while (($#)); do
  case "$1" in
    --out) OUT=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --episodes) EPISODES=$2; shift 2 ;;
    --train_only) EVAL=0; shift ;;
    --eval_only) TRAIN=0; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "comm-games: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
source scripts/lib/runs.sh
require_positive_ints comm-games JOBS EPISODES
require_build comm-games
mkdir -p "$OUT/runs"
OUT=$(cd "$OUT" && pwd)
cells=()
for s in 201 202 203; do
  cells+=("simple_speaker_listener MADDPG 0 $s" "simple_crypto MADDPG 0 $s"
          "simple_speaker_listener MADDPG 2 $s" "simple_speaker_listener RMADDPG 2 $s")
done
run_dir() { echo "$OUT/runs/$1/${2}_lambda${3}_seed$4"; }
total=${#cells[@]}
train_one() {  # k scenario algo lambda seed
  local dir
  dir=$(run_dir "$2" "$3" "$4" "$5")
  [[ -f "$dir/DONE" ]] && return 0
  echo "comm-games: [$1/$total] start ${dir#"$OUT"/} $(date -u +%H:%M:%S)"
  if train_run "$dir" "$EPISODES" "env.scenario=$2,algorithm.agents=$3,algorithm.adversaries=$3,env.reward_uncertainty.lambda=$4,seed=$5"; then
    echo "comm-games: [$1/$total] trained ${dir#"$OUT"/} in $(cat "$dir/DONE") s"
  else
    echo "comm-games: FAILED ${dir#"$OUT"/}; see its train.log" >&2
    return 1
  fi
}
if ((TRAIN)); then
  echo "comm-games: $total runs into $OUT, $JOBS at a time, binaries $BUILD"
  run_cells "$JOBS" train_one "${cells[@]}" || { echo "comm-games: some runs failed" >&2; exit 1; }
fi
((EVAL)) || exit 0
for c in "${cells[@]}"; do
  read -r sc a l s <<< "$c"
  run=$(run_dir "$sc" "$a" "$l" "$s")
  [[ -f $run/DONE ]] || continue
  eval_json "$OUT/eval/$sc/lambda$l/$a/s$s.json" "$run" "$run" "$l" 1000 comm-games
done
python3 scripts/comm_games_report.py "$OUT"
