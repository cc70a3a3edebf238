#!/usr/bin/env bash
# Commits the records of the finished runs (those with DONE) of a results directory that are
# not committed yet, and the evaluations under DIR/**/eval. A run's record is what evaluation
# and the reports need, and no training state: config.textproto (as it ran), DONE (its
# training seconds), metrics.csv, policy.rmpol (the actors' weights; codec/policy_export.h) and,
# from runs trained with --diagnose_every, diagnostics.csv (learner/training_probe.h), and the
# run's evaluation, eval.json (scripts/sweep.py eval).
# algorithm.ckpt, metrics.jsonl, the TensorBoard events and train.log stay in the run directory
# and are ignored (.gitignore). A run with an algorithm.ckpt but no policy.rmpol (trained by
# binaries older than the export) gets one first, written by RMARLCTL (default
# build/tools/rmarlctl). Safe to call while the grid trains: a run without DONE is left alone.
#   scripts/commit-runs.sh DIR [MESSAGE]
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:?usage: scripts/commit-runs.sh DIR [MESSAGE]}
[[ -d "$DIR" ]] || { echo "commit-runs: no directory $DIR" >&2; exit 2; }
RMARLCTL=${RMARLCTL:-${BUILD_DIR:-build}/tools/rmarlctl}
RECORD=(config.textproto DONE metrics.csv policy.rmpol diagnostics.csv eval.json)
added=0
while IFS= read -r done_file; do
  run=$(dirname "$done_file")
  if [[ ! -f $run/policy.rmpol && -f $run/algorithm.ckpt ]]; then
    "$RMARLCTL" policy --run_dir="$run" --from_checkpoint --json > /dev/null ||
      { echo "commit-runs: $run: could not write its policy export" >&2; exit 1; }
  fi
  files=()
  for f in "${RECORD[@]}"; do
    if [[ -f $run/$f ]]; then files+=("$run/$f")
    elif [[ $f != policy.rmpol && $f != diagnostics.csv && $f != eval.json ]]; then
      echo "commit-runs: $run has no $f" >&2; exit 1
    fi
  done
  [[ -f $run/policy.rmpol ]] || echo "commit-runs: $run has no policy.rmpol (nor a checkpoint to write it from): committed without" >&2
  if [[ -n $(git status --porcelain -- "${files[@]}") ]]; then
    git add -- "${files[@]}"
    added=$((added + 1))
  fi
done < <(find "$DIR" -name DONE -path '*/runs/*' | sort)
while IFS= read -r eval_dir; do git add -- "$eval_dir"; done < <(find "$DIR" -type d -name eval | sort)
if git diff --cached --quiet; then
  echo "commit-runs: nothing new in $DIR"
  exit 0
fi
git commit -q -m "${2:-Results: $added finished runs of $DIR}" && git log --oneline -1
