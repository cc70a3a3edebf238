#!/usr/bin/env bash
# README's "A game written in Python, trained by the cluster", run as written on a small
# budget: the game file and the launch-local command are taken from README.md, the budget
# and run directory appended. Checks that the learner trained the external game to its end,
# that both Python actors started and stored its budget (with mutual TLS and their own
# tokens, launch-local's default) and that the trained policy plays it from Python.
# Bounded by `timeout`.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
RUN=$(mktemp -d /tmp/rmarl_python_env.XXXXXX)
trap 'rm -rf "$RUN"' EXIT
fail() { echo "python_env_test: $*" >&2; echo "--- output" >&2; cat "$RUN/out.txt" >&2 || true
         tail -n 20 "$RUN"/run/*.log >&2 || true; exit 1; }
B=$(cd "${BUILD_DIR:-build}" && pwd)
# The README's sh block of that section: the heredoc writing reach.py, then the command.
python3 - "$ROOT/README.md" "$RUN/example.sh" <<'PY'
import sys
text = open(sys.argv[1]).read().split("### A game written in Python, trained by the cluster", 1)[1]
block = text.split("```sh\n", 1)[1].split("```", 1)[0]
assert "cat > reach.py" in block and "scripts/launch-local.sh --python_env=reach:make" in block
open(sys.argv[2], "w").write(block)
PY
cd "$RUN"
# Run from RUN (where reach.py lands), with the repository's launch script.
sed -i "s|^scripts/launch-local.sh|\"$ROOT/scripts/launch-local.sh\"|" example.sh
sed -i 's|learner.max_env_steps=300000|learner.max_env_steps=6000,replay.rate_limiter.min_size_to_sample=1024,algorithm.learning_starts=1024 --run_dir '"$RUN"'/run --status_every 5|' example.sh
BUILD_DIR="$B" timeout 240 bash example.sh >"$RUN/out.txt" 2>&1 || fail "the README example failed"
grep -q "finished at" "$RUN/run/learner.log" || fail "the learner did not finish"
grep -q 'scenario: "reach_make"' "$RUN/run/config.textproto" || fail "not the external game's config"
grep -q "action_space: DISCRETE" "$RUN/run/config.textproto" || fail "no Discrete agent"
for i in 1 2; do grep -q "policy version" "$RUN/run/actor-$i.log" || fail "actor $i did not start"; done
# Together the actors stored the run's budget (which actor got there first is a race).
stored=$(grep -ohE "'transitions_acked': [0-9]+" "$RUN"/run/actor-*.log | awk '{s += $2} END {print s + 0}')
((stored >= 6000)) || fail "the actors stored $stored transitions, want >= 6000"
PYTHONPATH="$B/python:$RUN" timeout 60 /usr/bin/python3 - "$RUN/run/learner" <<'PY' || fail "python"
import sys
import numpy as np
import rmarl
import reach
policy = rmarl.Policy.load(sys.argv[1])
assert policy.agents == ["pusher", "chooser"], policy.agents
env = reach.make()
obs, _ = env.reset(seed=1)
while env.agents:
    out = policy.act(obs)
    assert out["pusher"].shape == (2,) and ((out["pusher"] >= 0) & (out["pusher"] <= 1)).all()
    assert out["chooser"].shape == (4,) and abs(float(out["chooser"].sum()) - 1) < 1e-5
    obs, *_ = env.step({"pusher": out["pusher"], "chooser": int(np.argmax(out["chooser"]))})
PY
echo "python_env_test: OK"
