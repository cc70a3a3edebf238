#!/bin/bash
cd /work/main
for round in 1 2 3; do
  for b in build-pre build; do
    tag=$(basename $b)
    echo "$(date +%T) round $round $tag replay"
    $b/bench/replay_bench --reps=3 --json_out=/tmp/sbs13/replay_${tag}_$round.json > /tmp/sbs13/replay_${tag}_$round.txt 2>&1
  done
done
for b in build-pre build; do
  tag=$(basename $b)
  echo "$(date +%T) $tag e2e"
  BUILD_DIR=$b bash bench/e2e_bench.sh --actors "1 2" --warmup_s 10 --window_s 20 --json_out /tmp/sbs13/e2e_${tag}_1.json > /tmp/sbs13/e2e_${tag}_1.txt 2>&1
done
echo "$(date +%T) done"
