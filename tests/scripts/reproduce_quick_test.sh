#!/usr/bin/env bash
# scripts/reproduce-paper.sh --quick end to end on a tiny budget: trains the 2 x 2 grid, runs
# the cross-play evaluation and checks every output file and its schema; then the bad inputs
# of `rmarlctl eval`. Bounded by `timeout`.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=$(mktemp -d /tmp/rmarl_quick_test.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "reproduce_quick_test: $*" >&2; tail -n 30 "$OUT/log.txt" >&2 || true; exit 1; }
CTL=${BUILD_DIR:-build}/tools/rmarlctl

timeout 600 scripts/reproduce-paper.sh --quick --jobs 2 --out "$OUT/r" >"$OUT/log.txt" 2>&1 \
  || fail "reproduce-paper.sh --quick failed"
R=$OUT/r
for sc in simple_spread simple_push; do
  for a in MADDPG RMADDPG; do
    d=$R/runs/$sc/${a}_lambda0_seed1
    for f in DONE config.textproto algorithm.ckpt policy.rmpol metrics.csv metrics.jsonl train.log; do
      [[ -s $d/$f ]] || fail "missing $d/$f"
    done
    grep -q "agents: $a" "$d/config.textproto" || fail "$d: config does not train $a"
  done
  [[ -s $R/table_$sc.csv && -s $R/table_$sc.md && -s $R/fig1_${sc}_lambda0.png ]] \
    || fail "missing table or figure for $sc"
done
for f in fig2_success_lambda0.png fig2_cover_lambda0.png fig3_spread.png provenance.md; do [[ -s $R/$f ]] || fail "missing $f"; done
head -n1 "$R/table_simple_spread.csv" | grep -q "^scenario,lambda,agents,adversaries,evaluations,episodes_each,success,success_ci95,min_dist_sum,min_dist_sum_ci95,occupied_landmarks,occupied_landmarks_ci95,collisions,collisions_ci95,covered_any_step,covered_any_step_ci95,agents_true_return,agents_true_return_ci95$" \
  || fail "table_simple_spread.csv header: $(head -n1 "$R/table_simple_spread.csv")"
head -n1 "$R/table_simple_push.csv" | grep -q "agent_on_target_steps,agent_on_target_steps_ci95,adversary_on_target_steps" \
  || fail "table_simple_push.csv header: $(head -n1 "$R/table_simple_push.csv")"
[[ $(($(wc -l < "$R/table_simple_push.csv"))) -eq 5 ]] || fail "keep-away: expected 4 cross-play rows (2 x 2)"
[[ $(ls "$R"/eval/simple_push/lambda0/*/*.json | wc -l) -eq 4 ]] || fail "keep-away: expected 4 evaluations"
# The verdict report on the quick grid (one seed: every interval is undefined, so every
# verdict must read "overlapping").
python3 scripts/grid_report.py "$R" --scenarios "simple_spread simple_push" --lambdas 0 --seeds 1 \
  --algorithms "MADDPG RMADDPG" > "$OUT/verdicts.md" || fail "grid_report.py failed"
grep -q "^| agent | agent_on_target_steps | larger | " "$OUT/verdicts.md" || fail "verdicts: no keep-away row"
grep -q "| 1.00 |\|paper" "$OUT/verdicts.md" || fail "verdicts: no paper column"
if grep -q "R-MADDPG above\|R-MADDPG below" "$OUT/verdicts.md"; then fail "verdicts: a verdict from one seed"; fi
[[ -s $R/verdicts.json ]] || fail "no verdicts.json"
python3 - "$R" <<'PY' || fail "eval JSON schema"
import json, glob, sys
for f in glob.glob(sys.argv[1] + "/eval/*/*/*/*.json") + glob.glob(sys.argv[1] + "/eval/*/*/*.json"):
    e = json.load(open(f))
    assert e["episodes"] == 20 and e["lambda"] == 0, f
    for k, v in e["metrics"].items():
        assert set(v) == {"mean", "ci95", "std"}, (f, k)
PY
grep -q "git commit:" "$R/provenance.md" || fail "provenance without the commit"
grep -q "machine:" "$R/provenance.md" || fail "provenance without the machine"

# Resumable: a second run skips every trained run.
timeout 300 scripts/reproduce-paper.sh --quick --jobs 2 --out "$R" >"$OUT/log2.txt" 2>&1 || fail "rerun failed"
[[ $(grep -c "skip" "$OUT/log2.txt") -eq 4 ]] || fail "rerun did not skip the 4 finished runs"

# Bad input of rmarlctl eval: a clear error naming the problem.
expect() {  # code substring args...
  local code=$1 want=$2; shift 2
  set +e; "$CTL" eval "$@" --progress=false >"$OUT/o.txt" 2>"$OUT/e.txt"; local got=$?; set -e
  [[ $got -eq $code ]] || fail "rmarlctl eval $*: exit $got, expected $code ($(cat "$OUT/e.txt"))"
  grep -q -- "$want" "$OUT/e.txt" || fail "rmarlctl eval $*: '$(cat "$OUT/e.txt")' lacks '$want'"
}
S=$R/runs/simple_spread/MADDPG_lambda0_seed1
P=$R/runs/simple_push/MADDPG_lambda0_seed1
expect 2 "same scenario" --agents="$P" --adversaries="$S"
expect 1 "not a training run" --agents="$OUT/missing"
expect 2 "episodes: must be >= 1" --agents="$S" --episodes=0
mkdir -p "$OUT/mixed" && cp "$S/config.textproto" "$OUT/mixed/" && cp "$P/algorithm.ckpt" "$OUT/mixed/"
expect 2 "2 agents, simple_spread has 3" --agents="$OUT/mixed"
mkdir -p "$OUT/mixed_export" && cp "$S/config.textproto" "$OUT/mixed_export/" && cp "$P/policy.rmpol" "$OUT/mixed_export/"
expect 2 "scenario is simple_push, the config's game is simple_spread" --agents="$OUT/mixed_export"
echo "reproduce_quick_test: OK"
