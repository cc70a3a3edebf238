#!/usr/bin/env bash
# The main job: a local cluster (replay server, learner, N actors on loopback) training on an
# embedded default config. The distributed service lands with issue 5; until then this script
# installs and builds everything and says so, instead of pretending to train.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
echo
echo "launch-local: the distributed training service is not yet available in this version"
echo "of rmarl (the learner and actors land with issue 5). What runs today:"
echo "  build/envs/rmarl-envcheck tests/data/mpe_golden/*.json   # parity with OpenAI's MPE"
echo "  build/replay/rmarl-replay --config=deploy/configs/simple_spread.textproto"
echo "  build/bench/env_bench; build/bench/replay_bench           # throughput (JSON)"
exit 3
