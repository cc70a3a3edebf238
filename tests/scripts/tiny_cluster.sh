# Sourced by the tests that need a running tiny cluster (dashboard_test.sh, prometheus_test.sh):
#   start_tiny_cluster RUN_DIR OUT_FILE [launch-local arguments...]
# starts scripts/launch-local.sh (1 actor of 16 games, a run that does not end by itself,
# bounded by `timeout 300`) in the background, sets LAUNCH to its pid and waits (at most
# 120 s) for RUN_DIR/endpoints.json; returns 1 if it never appears. stop_tiny_cluster stops
# it (the actors flush, the servers checkpoint) and waits. Needs BUILD (the build dir).
start_tiny_cluster() {
  local run=$1 out=$2
  shift 2
  BUILD_DIR=$BUILD timeout 300 scripts/launch-local.sh --run_dir "$run" --actors 1 --envs 16 \
    --status_every 60 --set learner.max_env_steps=100000000 "$@" >"$out" 2>&1 &
  LAUNCH=$!
  for _ in $(seq 1 1200); do [[ -s "$run/endpoints.json" ]] && return 0; sleep 0.1; done
  return 1
}

stop_tiny_cluster() {
  [[ -n "${LAUNCH:-}" ]] && kill -TERM "$LAUNCH" 2>/dev/null && { wait "$LAUNCH" 2>/dev/null || true; }
  LAUNCH=""
}
