#!/usr/bin/env bash
# scripts/check-layering.py: the tree is clean, and a forbidden edge in a copy of one file
# (envs including the config layer; replay's table including gRPC) makes it fail, naming it.
set -euo pipefail
cd "$(dirname "$0")/../.."
python3 scripts/check-layering.py
T=$(mktemp -d /tmp/rmarl_layering.XXXXXX)
trap 'rm -rf "$T"' EXIT
mkdir -p "$T/envs" "$T/replay" "$T/tools"
printf '#include "config/config.h"\n' > "$T/envs/bad.cc"
printf '#include "grpcpp/grpcpp.h"\n#include "base/rng.h"\n' > "$T/replay/table.cc"
printf '#include "learner/trainer.h"\n' > "$T/tools/fine.cc"
set +e
out=$(python3 scripts/check-layering.py --root "$T"); rc=$?
set -e
[[ $rc == 1 ]] || { echo "layering_test: expected exit 1, got $rc: $out" >&2; exit 1; }
[[ $out == *"envs/bad.cc:1: envs may not include config"* ]] || { echo "layering_test: $out" >&2; exit 1; }
[[ $out == *"replay/table.cc:1: replay_core must not include gRPC"* ]] || { echo "layering_test: $out" >&2; exit 1; }
[[ $out == *"2 violation(s)"* ]] || { echo "layering_test: tools/ is free to include anything: $out" >&2; exit 1; }
echo "layering_test: OK"
