#!/usr/bin/env bash
# scripts/nature-study.sh --quick end to end on a tiny budget (3 variants x 2 scenarios at
# lambda 2): training, evaluation, the report; then its bad inputs. Bounded by `timeout`.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=$(mktemp -d /tmp/rmarl_nature_quick.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "nature_study_quick_test: $*" >&2; tail -n 30 "$OUT/log.txt" >&2 || true; exit 1; }

timeout 600 scripts/nature-study.sh --quick --jobs 2 --out "$OUT/s" >"$OUT/log.txt" 2>&1 \
  || fail "nature-study.sh --quick failed"
S=$OUT/s
for sc in simple_spread simple_push; do
  for v in maddpg box ball; do
    d=$S/runs/$sc/${v}_lambda2_seed1
    [[ -s $d/DONE && -s $d/metrics.csv ]] || fail "missing run $d"
  done
done
grep -q "nature_form: MODEL_BALL" "$S/runs/simple_spread/ball_lambda2_seed1/config.textproto" \
  || fail "the ball variant did not train MODEL_BALL"
[[ -s $S/eval/simple_spread/lambda2/ball/s1.json ]] || fail "missing the spread evaluation"
[[ -s $S/eval/simple_push/lambda2/ball_vs_maddpg/s1_s1.json ]] || fail "missing keep-away agents eval"
[[ -s $S/eval/simple_push/lambda2/maddpg_vs_ball/s1_s1.json ]] || fail "missing keep-away adversary eval"
grep -q "covered_any_step" "$S/summary.md" || fail "summary.md lacks the cover metric"
grep -q "| ball | 1 |" "$S/summary.md" || fail "summary.md lacks the ball row"
python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$S/summary.json" || fail "summary.json"
# Resumable: a second run trains nothing.
scripts/nature-study.sh --quick --jobs 2 --out "$OUT/s" >"$OUT/log2.txt" 2>&1 || fail "rerun failed"
! grep -q "trained" "$OUT/log2.txt" || fail "the rerun trained again"

# Bad input names the flag and exits 2.
set +e
msg=$(scripts/nature-study.sh --variants "box cube" --out "$OUT/x" 2>&1); rc=$?
set -e
[[ $rc == 2 && $msg == *"--variants: unknown variant 'cube'"* ]] || fail "unknown variant: rc $rc: $msg"
set +e
msg=$(scripts/nature-study.sh --episodes 0 --out "$OUT/x" 2>&1); rc=$?
set -e
[[ $rc == 2 && $msg == *"--episodes must be a positive integer"* ]] || fail "bad episodes: rc $rc: $msg"
scripts/nature-study.sh --list | grep -q "^team_next " || fail "--list lacks team_next"
echo "nature_study_quick_test: OK"
