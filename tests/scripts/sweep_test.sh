#!/usr/bin/env bash
# scripts/sweep.py end to end on a tiny spec, with this build's binaries: list, run (two runs,
# their records and DONE), a second run trains nothing, a run stopped midway (no DONE) is
# trained again, eval writes each run's eval.json with both sides against the panel, and a
# bad spec is refused naming the field.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=$(cd "${BUILD_DIR:-build}" && pwd)
T=$(mktemp -d /tmp/rmarl_sweep.XXXXXX)
trap 'rm -rf "$T"' EXIT
fail() { echo "sweep_test: $*" >&2; exit 1; }
mkdir -p "$T/bins/c0ffee"
ln -s "$BUILD" "$T/bins/c0ffee/build"
export RMARL_BINARIES=$T/bins
cat > "$T/spec.json" <<JSON
{"out": "$T/study", "commit": "c0ffee",
 "arms": {"MADDPG": ["algorithm.agents=MADDPG", "algorithm.adversaries=MADDPG"]},
 "blocks": [{"subdir": "a", "games": ["simple_push"], "lambdas": [1], "arms": ["MADDPG"],
             "seeds": [7, 8], "episodes": 40,
             "overrides": ["algorithm.batch_size=32", "replay.capacity=5000"]}],
 "eval": {"episodes": 20, "seed": 3,
          "panels": {"simple_push": {"1": ["$T/study/a/runs/simple_push/MADDPG_lambda1_seed7"]}}}}
JSON
out=$(python3 scripts/sweep.py list "$T/spec.json")
grep -q "sweep: 0/2 done" <<<"$out" || fail "list before: $out"
python3 scripts/sweep.py run "$T/spec.json" --jobs 2 > "$T/run1.txt" || fail "run: $(cat "$T/run1.txt")"
R=$T/study/a/runs/simple_push
for s in 7 8; do
  for f in DONE config.textproto metrics.csv policy.rmpol; do
    [[ -s $R/MADDPG_lambda1_seed$s/$f ]] || fail "no $f in seed $s"
  done
  grep -q "^seed: $s$" "$R/MADDPG_lambda1_seed$s/config.textproto" || fail "seed $s not in its config"
  grep -q "lambda: 1$" "$R/MADDPG_lambda1_seed$s/config.textproto" || fail "lambda not in the config"
  grep -q "batch_size: 32$" "$R/MADDPG_lambda1_seed$s/config.textproto" || fail "override lost"
  grep -q "max_env_steps: 1000$" "$R/MADDPG_lambda1_seed$s/config.textproto" || fail "budget not folded"
done
out=$(python3 scripts/sweep.py run "$T/spec.json")
grep -q "2 runs, 2 done, 0 to train" <<<"$out" || fail "resume trained again: $out"
rm "$R/MADDPG_lambda1_seed8/DONE"  # As a run stopped midway leaves it.
out=$(python3 scripts/sweep.py run "$T/spec.json")
grep -q "1 to train" <<<"$out" || fail "a run without DONE was not retrained: $out"
[[ -f $R/MADDPG_lambda1_seed8/DONE ]] || fail "the retrained run has no DONE"
python3 scripts/sweep.py eval "$T/spec.json" > "$T/eval.txt" || fail "eval: $(cat "$T/eval.txt")"
python3 - "$R" <<'PY' || fail "eval.json"
import json, sys
for s in (7, 8):
    e = json.load(open(f"{sys.argv[1]}/MADDPG_lambda1_seed{s}/eval.json"))
    sides = sorted(p["side"] for p in e["pairings"])
    assert sides == ["adversaries", "agents"], sides
    for p in e["pairings"]:
        r = p["result"]
        assert r["episodes"] == 20 and r["seed"] == 3 and r["lambda"] == 1, r
        run = f"MADDPG_lambda1_seed{s}"
        assert (r["agents_run"] if p["side"] == "agents" else r["adversaries_run"]).endswith(run), r
        assert "agent_on_target_steps" in r["metrics"], r
PY
out=$(python3 scripts/sweep.py eval "$T/spec.json")
grep -q "0 runs to evaluate" <<<"$out" || fail "eval again: $out"
echo '{"out": "x", "commit": "c", "arms": {"A": ["seed=1"]}, "blocks": [{"games": ["simple_push"], "lambdas": [0], "arms": ["B"], "seeds": [1], "episodes": 10}]}' > "$T/bad.json"
err=$(python3 scripts/sweep.py list "$T/bad.json" 2>&1) && fail "a bad spec was accepted"
grep -q "blocks\[0\].arms: 'B' is not in 'arms'" <<<"$err" || fail "bad spec: $err"
echo '{"out": "x", "commit": "c", "arms": {"A": ["seed"]}, "blocks": []}' > "$T/bad.json"
err=$(python3 scripts/sweep.py list "$T/bad.json" 2>&1) && fail "a bad override was accepted"
grep -q "arms.A: must be a list of 'field.path=value' strings" <<<"$err" || fail "bad override: $err"
echo "sweep_test: OK"
