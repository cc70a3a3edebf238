#!/bin/bash
# A/B: hosted cluster, hosted with nice'd actors, trainer 64 envs (early + matched windows).
set -u
O=/tmp/exp/out; mkdir -p $O
for r in $(seq ${R0:-1} ${R1:-4}); do
  echo "$(date +%T) round $r host"
  bash /tmp/exp/e2e_x.sh --actors 2 --host_replay --no_trainer > $O/host_$r.json 2>$O/host_$r.txt
  echo "$(date +%T) round $r host nice"
  ACTOR_PREFIX="nice -n 19" bash /tmp/exp/e2e_x.sh --actors 2 --host_replay --no_trainer > $O/hostnice_$r.json 2>$O/hostnice_$r.txt
  echo "$(date +%T) round $r trainer"
  TRAIN_EPISODES=16000 TRAINER_ENVS_X=64 bash /tmp/exp/e2e_x.sh --actors "" > $O/train_$r.json 2>$O/train_$r.txt
done
echo "$(date +%T) done"
