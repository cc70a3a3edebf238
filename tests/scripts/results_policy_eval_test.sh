#!/usr/bin/env bash
# The committed policy exports are the teams that were evaluated: committed cross-play
# evaluations (eval/**.json, written by `rmarlctl eval` from the runs' algorithm checkpoints
# before the checkpoints left the tree) are played again from the runs' policy.rmpol files,
# with each file's own agents, adversaries, lambda, episodes, seed and sampling, and the
# output must be the committed JSON, byte for byte.
#   tests/scripts/results_policy_eval_test.sh [--all] [--jobs N]
# Default: the first 4 evaluations (sorted by path) of every study whose runs have exports;
# --all: every one (about 0.7 s each).
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD_DIR:-build}
RMARLCTL=$BUILD/tools/rmarlctl
[[ -x $RMARLCTL ]] || { echo "results_policy_eval: no $RMARLCTL (build first)" >&2; exit 2; }
ALL=0 JOBS=1
while (($#)); do
  case $1 in
    --all) ALL=1; shift ;;
    --jobs) JOBS=$2; shift 2 ;;
    *) echo "results_policy_eval: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
python3 - "$RMARLCTL" "$ALL" "$JOBS" <<'PY'
import concurrent.futures, glob, json, os, subprocess, sys
rmarlctl, everything, jobs = os.path.abspath(sys.argv[1]), sys.argv[2] == "1", int(sys.argv[3])

def base_of(path, run):
    """The folder the evaluation's run paths are relative to: the nearest ancestor holding it."""
    d = os.path.dirname(path)
    while d not in ("", "/", "."):
        if os.path.exists(os.path.join(d, run, "config.textproto")):
            return d
        d = os.path.dirname(d)
    return "." if os.path.exists(os.path.join(run, "config.textproto")) else None

picked = []
for study in sorted(glob.glob("results/*/")):
    found = []
    for path in sorted(glob.glob(f"{study}**/eval/**/*.json", recursive=True)):
        e = json.load(open(path))
        if not isinstance(e, dict) or "agents_run" not in e:
            continue
        base = base_of(path, e["agents_run"])
        if base is None:
            sys.exit(f"FAIL: {path}: its agents_run {e['agents_run']} is not in the tree")
        if all(os.path.exists(os.path.join(base, r, "policy.rmpol"))
               for r in (e["agents_run"], e["adversaries_run"])):
            found.append((path, base, e))
    picked += found if everything else found[:4]
if not picked:
    sys.exit("FAIL: no committed evaluation of runs with policy exports")

def replay(item):
    path, base, e = item
    cmd = [rmarlctl, "eval", f"--agents={e['agents_run']}", f"--adversaries={e['adversaries_run']}",
           f"--lambda={e['lambda']:g}", f"--episodes={e['episodes']}", f"--seed={e['seed']}",
           "--json", "--progress=false"] + (["--sample"] if e["sample"] else [])
    out = subprocess.run(cmd, cwd=base, capture_output=True, text=True)
    want = open(path).read().strip()
    return path, out.returncode, out.stdout.strip(), out.stderr.strip(), want

bad = 0
with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
    for path, rc, got, err, want in pool.map(replay, picked):
        if rc != 0 or got != want:
            bad += 1
            print(f"FAIL: {path}: rmarlctl eval exit {rc} {err}\n  committed: {want}\n  replayed:  {got}",
                  file=sys.stderr)
print(f"results_policy_eval: {len(picked) - bad} of {len(picked)} committed evaluations replayed "
      "the same from the policy exports")
sys.exit(1 if bad else 0)
PY
