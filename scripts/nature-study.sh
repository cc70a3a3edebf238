#!/usr/bin/env bash
# The pre-registered nature study (results/<date>-nature-study/README.md has the protocol):
# trains every variant of R-MADDPG's nature, and MADDPG, with the single-process trainer,
# evaluates each run, and writes the study's tables and its decision.
#
#   scripts/nature-study.sh [--out DIR] [--episodes 20000] [--seeds "101 102 103"]
#       [--scenarios "simple_spread simple_push"] [--lambdas "0 2"] [--variants "..."]
#       [--eval_episodes 1000] [--jobs J] [--train_only] [--eval_only] [--quick]
#       [--list]
#
# Resumable: a finished run (its DONE file) and an existing evaluation are skipped; rerun with
# the same --out. --list prints every variant and its config overrides. --quick: a smoke run
# for CI (200 episodes, one seed, lambda 2, variants maddpg box ball, 20 eval episodes).
set -euo pipefail
cd "$(dirname "$0")/.."

# name | lambdas it runs at ("all", or the one lambda where it differs from another variant)
#      | config overrides
VARIANTS_TABLE="
maddpg|all|algorithm.agents=MADDPG,algorithm.adversaries=MADDPG
box|all|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX
box_rho0|positive|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX,algorithm.nature_rho=0
oracle|positive|algorithm.agents=MADDPG,algorithm.adversaries=MADDPG,algorithm.oracle_true_reward=true
box_fixed|all|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX,algorithm.nature_target_init_copy=true,algorithm.lr_reward_model=0.01,algorithm.lr_nature=0.001
team|all|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX,algorithm.nature_target_init_copy=true,algorithm.lr_reward_model=0.01,algorithm.lr_nature=0.001,algorithm.reward_model_scope=PER_TEAM
team_next|all|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX,algorithm.nature_target_init_copy=true,algorithm.lr_reward_model=0.01,algorithm.lr_nature=0.001,algorithm.reward_model_scope=PER_TEAM,algorithm.reward_model_input=NEXT_STATE
ball|all|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BALL,algorithm.nature_target_init_copy=true,algorithm.lr_reward_model=0.01
penalized|positive|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=PENALIZED
maddpg_before|shared_positive|algorithm.agents=MADDPG,algorithm.adversaries=MADDPG,env.reward_uncertainty.placement=BEFORE_SHARED_SUM
box_before|shared_positive|algorithm.agents=RMADDPG,algorithm.adversaries=RMADDPG,algorithm.nature_form=MODEL_BOX,env.reward_uncertainty.placement=BEFORE_SHARED_SUM
"
ALL_VARIANTS=$(awk -F'|' 'NF { printf "%s ", $1 }' <<< "$VARIANTS_TABLE")

EPISODES=20000 SEEDS="101 102 103" SCENARIOS="simple_spread simple_push" LAMBDAS="0 2"
VARIANTS=$ALL_VARIANTS EVAL_EPISODES=1000 JOBS=$(nproc) OUT="" TRAIN=1 EVAL=1
while (($#)); do
  case "$1" in
    --out) OUT=$2; shift 2 ;;
    --episodes) EPISODES=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --scenarios) SCENARIOS=$2; shift 2 ;;
    --lambdas) LAMBDAS=$2; shift 2 ;;
    --variants) VARIANTS=$2; shift 2 ;;
    --eval_episodes) EVAL_EPISODES=$2; shift 2 ;;
    --jobs) JOBS=$2; shift 2 ;;
    --train_only) EVAL=0; shift ;;
    --eval_only) TRAIN=0; shift ;;
    --quick) EPISODES=200 SEEDS="1" LAMBDAS="2" VARIANTS="maddpg box ball" EVAL_EPISODES=20; shift ;;
    --list) awk -F'|' 'NF { printf "%-14s %-16s %s\n", $1, $2, $3 }' <<< "$VARIANTS_TABLE"; exit 0 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "nature-study: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
source scripts/lib/runs.sh
require_positive_ints nature-study EPISODES EVAL_EPISODES JOBS
for v in $VARIANTS; do
  [[ " $ALL_VARIANTS " == *" $v "* ]] || { echo "nature-study: --variants: unknown variant '$v' (known: $ALL_VARIANTS)" >&2; exit 2; }
done
[[ -n "$OUT" ]] || OUT=results/$(date -u +%Y-%m-%d)-nature-study
mkdir -p "$OUT/runs"
OUT=$(cd "$OUT" && pwd)
BUILD=${BUILD_DIR:-build}
ensure_built

overrides_of() { awk -F'|' -v n="$1" '$1 == n { print $3 }' <<< "$VARIANTS_TABLE"; }
when_of() { awk -F'|' -v n="$1" '$1 == n { print $2 }' <<< "$VARIANTS_TABLE"; }
runs_at() {  # variant scenario lambda: does this cell differ from another variant's?
  local when; when=$(when_of "$1")
  case "$when" in
    all) return 0 ;;
    positive) [[ "$3" != 0 ]] ;;
    shared_positive) [[ "$3" != 0 && "$2" == simple_spread ]] ;;
  esac
}

cells=()
for v in $VARIANTS; do for sc in $SCENARIOS; do for l in $LAMBDAS; do for s in $SEEDS; do
  runs_at "$v" "$sc" "$l" && cells+=("$v $sc $l $s")
done; done; done; done
[[ ${#cells[@]} -gt 0 ]] || { echo "nature-study: no run in this selection" >&2; exit 2; }

train_one() {  # index variant scenario lambda seed
  local k=$1 v=$2 sc=$3 l=$4 s=$5
  local dir="$OUT/runs/$sc/${v}_lambda${l}_seed${s}"
  [[ -f "$dir/DONE" ]] && return 0
  if train_run "$dir" "$EPISODES" "env.scenario=$sc,env.reward_uncertainty.lambda=$l,seed=$s,$(overrides_of "$v")"; then
    echo "nature-study: [$k/${#cells[@]}] trained $sc/${v}_lambda${l}_seed${s} in $(cat "$dir/DONE") s"
  else
    echo "nature-study: FAILED $sc/${v}_lambda${l}_seed${s}; see $dir/train.log" >&2
    return 1
  fi
}

if ((TRAIN)); then
  echo "nature-study: ${#cells[@]} runs of $EPISODES episodes into $OUT/runs, $JOBS at a time"
  run_cells "$JOBS" train_one "${cells[@]}" || { echo "nature-study: some runs failed" >&2; exit 1; }
fi
((EVAL)) || exit 0

# Evaluation: cooperative navigation plays each run alone; keep-away plays each run's agents
# against every MADDPG adversary of the same lambda (and seeds), and each run's adversary
# against every MADDPG agents team.
eval_one() {  # out.json agents_run adversaries_run lambda: only pairs of finished runs
  [[ -f "$2/DONE" && -f "$3/DONE" ]] || return 0
  eval_json "$1" "$2" "$3" "$4" "$EVAL_EPISODES" nature-study
}
echo "nature-study: evaluating ($EVAL_EPISODES episodes each)"
for cell in "${cells[@]}"; do
  read -r v sc l s <<< "$cell"
  run="$OUT/runs/$sc/${v}_lambda${l}_seed${s}"
  if [[ $sc == simple_spread ]]; then
    eval_one "$OUT/eval/$sc/lambda$l/$v/s$s.json" "$run" "$run" "$l"
  else
    for t in $SEEDS; do
      eval_one "$OUT/eval/$sc/lambda$l/${v}_vs_maddpg/s${s}_s$t.json" "$run" "$OUT/runs/$sc/maddpg_lambda${l}_seed$t" "$l"
      eval_one "$OUT/eval/$sc/lambda$l/maddpg_vs_${v}/s${t}_s$s.json" "$OUT/runs/$sc/maddpg_lambda${l}_seed$t" "$run" "$l"
    done
  fi
done
python3 scripts/nature_study_report.py --out "$OUT" --seeds "$SEEDS" --lambdas "$LAMBDAS" \
  --scenarios "$SCENARIOS" --variants "$VARIANTS"
