#!/usr/bin/env bash
# The main job: a local cluster (replay server, learner, N actors on loopback) training on an
# embedded default config. The distributed service lands with issue 5; until then this script
# installs and builds everything and says so, instead of pretending to train.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
echo
echo "launch-local: the distributed training service (replay, learner, actors) is not yet"
echo "available in this version of rmarl. What runs today: the particle-game engine —"
echo "  build/envs/rmarl-envcheck tests/data/mpe_golden/*.json   # parity with OpenAI's MPE"
echo "  build/bench/env_bench                                      # env throughput (JSON)"
exit 3
