#!/usr/bin/env bash
# Every committed study's report regenerates the same from its committed record: the runs'
# config.textproto, DONE and metrics.csv, and the evaluations under eval/ (no checkpoint, no
# other metrics file, no binary). Each study is copied to a scratch folder with only those
# inputs (everything under its runs/ and eval/ folders), its report generator runs there as
# its README says, and every text file the generator writes must equal the committed one,
# byte for byte. A study's hand-written files (its README where it is not generated,
# provenance.md) are not inputs and are not compared; paper-tables.sh's provenance.md holds
# the machine and the commit, and is not compared either. Figures (PNG) are not compared.
#   tests/scripts/results_regenerate_test.sh [STUDY...]   (default: every study below)
set -euo pipefail
cd "$(dirname "$0")/../.."
T=$(mktemp -d /tmp/rmarl_results_regen.XXXXXX)
trap 'rm -rf "$T"' EXIT
R=results
fail=0

# Copies STUDY's inputs (runs/ and eval/ folders, at any depth) into $T/STUDY.
inputs() {
  local s=$1
  mkdir -p "$T/$s"
  (cd "$R/$s" && find . -type f \( -path '*/runs/*' -o -path '*/eval/*' \) -print0 |
     tar --null -T - -cf -) | tar -xf - -C "$T/$s"
}

# Compares every FILE (paths relative to the study) of $T/STUDY with results/STUDY.
expect_same() {
  local s=$1 f
  shift
  for f in "$@"; do
    if [[ ! -f "$T/$s/$f" ]]; then
      echo "FAIL: $s/$f was not regenerated" >&2; fail=1
    elif ! cmp -s "$T/$s/$f" "$R/$s/$f"; then
      echo "FAIL: $s/$f differs from the committed report:" >&2
      diff "$R/$s/$f" "$T/$s/$f" | head -20 >&2 || true
      fail=1
    fi
  done
  echo "results_regenerate: $s: $# files regenerated the same"
}

# The text files of the committed study that are neither inputs nor hand-written.
reports() {
  local s=$1
  shift
  (cd "$R/$s" && find . -type f ! -path '*/runs/*' ! -path '*/eval/*' ! -name '*.png' \
     ! -name provenance.md "$@" | sed 's|^\./||' | sort)
}

studies=("$@")
((${#studies[@]})) || studies=(2026-12-13 2026-12-15-grid 2026-12-14-nature-study
  2026-12-21-comm-games 2026-12-21-continuous 2026-12-21-tables 2026-12-25-remedies)
for s in "${studies[@]}"; do
  inputs "$s"
  case $s in
    2026-12-13)
      scripts/paper-tables.sh --out "$T/$s" --scenarios "simple_spread simple_push" \
        --algorithms "MADDPG RMADDPG" --lambdas "0 2" --seeds "1 2 3" --eval_episodes 1000 \
        --episodes 60000 > /dev/null
      mapfile -t files < <(reports "$s" ! -name README.md) ;;
    2026-12-15-grid)
      scripts/paper-tables.sh --out "$T/$s" \
        --scenarios "simple_spread simple_push simple_adversary simple_tag" \
        --algorithms "MADDPG M3DDPG RMADDPG" --lambdas "0 2" --seeds "201 202 203" \
        --eval_episodes 1000 --episodes 60000 > /dev/null
      python3 scripts/grid_report.py "$T/$s" > "$T/$s/verdicts.md"
      mapfile -t files < <(reports "$s" ! -name README.md ! -path './diagnostics/*') ;;
    2026-12-14-nature-study)
      python3 scripts/nature_study_report.py --out "$T/$s" --seeds "101 102 103" \
        --lambdas "0 2" --scenarios "simple_spread simple_push" \
        --variants "maddpg box box_rho0 oracle box_fixed team team_next ball penalized maddpg_before box_before" \
        > /dev/null
      mapfile -t files < <(reports "$s" ! -name README.md) ;;
    2026-12-21-comm-games)
      python3 scripts/comm_games_report.py "$T/$s" > /dev/null
      mapfile -t files < <(reports "$s") ;;
    2026-12-21-continuous)
      python3 scripts/continuous_report.py "$T/$s" > /dev/null
      mapfile -t files < <(reports "$s" ! -name PROVENANCE) ;;
    2026-12-21-tables)
      [[ -d $T/2026-12-15-grid ]] || inputs 2026-12-15-grid
      cp README.md "$T/README.md"
      python3 scripts/tables_report.py "$T/$s" --old "$T/2026-12-15-grid" --readme "$T/README.md" > /dev/null
      cmp -s README.md "$T/README.md" || {
        echo "FAIL: README.md's generated verdict is not the tables' (scripts/tables_report.py --readme):" >&2
        diff README.md "$T/README.md" >&2 || true; fail=1; }
      mapfile -t files < <(reports "$s") ;;
    2026-12-25-remedies)
      for stage in diagnosis diagnosis2; do
        if [[ -d $R/$s/$stage ]]; then python3 scripts/diagnosis_report.py "$T/$s/$stage" > /dev/null; fi
      done
      if [[ -d $R/$s/pilot ]]; then
        python3 scripts/remedies_report.py "$T/$s/pilot" --stage pilot > /dev/null
      fi
      for stage in confirmation gap60; do  # Each says in its report.json which stage wrote it.
        if [[ -f $R/$s/$stage/report.json ]]; then
          python3 scripts/remedies_report.py "$T/$s/$stage" --stage \
            "$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["stage"])' "$R/$s/$stage/report.json")" > /dev/null
        fi
      done
      mapfile -t files < <(reports "$s" ! -path ./README.md ! -name PROTOCOL.md ! -name diagnosis.json \
                                    ! -name study.json) ;;
    *) echo "results_regenerate: no generator known for study $s" >&2; exit 2 ;;
  esac
  ((${#files[@]})) || { echo "FAIL: $s: no report file to compare" >&2; fail=1; continue; }
  expect_same "$s" "${files[@]}"
done
if ((fail)); then echo "results_regenerate: FAILED" >&2; exit 1; fi
echo "results_regenerate: every report regenerated the same"
