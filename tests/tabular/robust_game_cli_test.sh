#!/usr/bin/env bash
# rmarlctl robust-game solve | learn: outputs, JSON, exit codes and bad input.
# Usage: robust_game_cli_test.sh RMARLCTL SOURCE_DIR
set -euo pipefail
ctl="$1"
src="$2"
games="$src/tabular/games"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# expect RC PATTERN CMD...: runs CMD, checks its exit code and that stdout+stderr match.
expect() {
  local want_rc="$1" pattern="$2"
  shift 2
  local rc=0
  "$@" >"$tmp/out" 2>&1 || rc=$?
  [[ "$rc" == "$want_rc" ]] || { cat "$tmp/out" >&2; fail "$* exited $rc, want $want_rc"; }
  grep -qE -- "$pattern" "$tmp/out" || { cat "$tmp/out" >&2; fail "$*: no match for '$pattern'"; }
}

expect 0 "pennies +0 +0\.200000 .*zero-sum LP" "$ctl" robust-game solve "$games/two_state_zero_sum.textproto"
expect 0 "epsilon 0\)" "$ctl" robust-game solve "$games/two_state_zero_sum.textproto"
expect 0 "only +0 +2\.500000 +0:0\.5000 1:0\.5000 +v0:0\.5000 v1:0\.5000" \
  "$ctl" robust-game solve "$games/hedge.textproto"

"$ctl" robust-game solve "$games/robust_matching_pennies.textproto" --json >"$tmp/solve.json"
python3 - "$tmp/solve.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
a0, a1 = j["states"][0]["agents"]
assert j["converged"] and j["agents"] == 2, j
assert abs(a0["value"] + 1 / 7) < 1e-12, a0
assert abs(a1["policy"][0] - 4 / 7) < 1e-12, a1
assert a0["nature"]["kind"] == "box", a0
assert j["residual"]["epsilon"] < 1e-12, j["residual"]
PY

"$ctl" robust-game learn "$games/stochastic_zero_sum.textproto" --steps=20000 --json \
  --progress=false >"$tmp/learn.json"
python3 - "$tmp/learn.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert len(j["trace"]) == 20 and j["trace"][-1]["step"] == 20000, j["trace"]
assert j["trace"][-1]["value_error"] < 0.05, j["trace"][-1]
assert sum(j["visits"]) == 20000, j["visits"]
PY
expect 0 "^ +100000 " "$ctl" robust-game learn "$games/stochastic_zero_sum.textproto"
expect 0 "every nature choice updated" "$ctl" robust-game learn "$games/hedge.textproto" \
  --steps=1000 --update_all_choices --schedule=harmonic --tau=10

# Not certified: too few iterations -> exit 1, said so.
expect 1 "NOT converged: after 3 iterations the last change was 0\.0625, error bound" "$ctl" robust-game solve \
  "$games/two_state_zero_sum.textproto" --max_iterations=3
# Beyond the budget of the exact general-sum solver: stopped, said where, exit 1.
expect 1 "state play: no certified stage equilibrium within 1 Newton solves" "$ctl" \
  robust-game solve "$games/degraded_pennies.textproto" --max_newton_solves=1
expect 0 "no reference solution" "$ctl" robust-game learn "$games/degraded_pennies.textproto" \
  --max_newton_solves=1 --steps=100
# Bad input: exit 2, the message naming the entry or flag, before any work.
expect 2 'bad_rows.textproto: states\[0\] \("pennies"\)\.transition\[1\]\.p: sums to 0\.9, want 1' \
  "$ctl" robust-game solve "$src/tests/data/robust_games/bad_rows.textproto"
expect 2 "missing\.textproto: cannot read" "$ctl" robust-game solve "$tmp/missing.textproto"
expect 2 "--schedule: 'fast' is not one of" "$ctl" robust-game learn \
  "$games/hedge.textproto" --schedule=fast
expect 2 "--alpha: must be in \(0, 1\], got 0" "$ctl" robust-game learn \
  "$games/hedge.textproto" --alpha=0
expect 2 "--omega: must be in" "$ctl" robust-game learn "$tmp/missing.textproto" --omega=2
expect 2 "usage: rmarlctl robust-game" "$ctl" robust-game solve
expect 2 "usage: rmarlctl robust-game" "$ctl" robust-game fit "$games/hedge.textproto"
echo "robust-game CLI: all checks passed"
