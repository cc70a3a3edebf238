# rmarl on one Docker host: a replay server, a learner and N actors on the compose network,
# with mutual TLS and per-role tokens; every actor has credentials of its own. Make them first
# (kept across runs):
#   scripts/make-certs.sh deploy/credentials --actors 2
#   sudo chown -R 10001:10001 deploy/credentials   # secrets are mounted as they are (uid 10001)
#   docker-compose -f deploy/docker-compose.yml up --build
#   RMARL_CONFIG=simple_tag.textproto docker-compose -f deploy/docker-compose.yml up -d
#   build/tools/rmarlctl status --learner=127.0.0.1:50052 --replay=127.0.0.1:50051 \
#       --tls_ca=deploy/credentials/ca.pem --tls_cert=deploy/credentials/monitor.pem \
#       --tls_key=deploy/credentials/monitor.key --token_file=deploy/credentials/monitor.token
# More actors: run make-certs.sh with --actors N, and copy the actor-2 service and its three
# secrets as actor-3 and so on. (--scale would give every replica the same credentials; the
# servers then bind no actor id: scripts/make-certs.sh --shared_actor_token, weaker.)
#   docker-compose -f deploy/docker-compose.yml stop     # SIGTERM: both servers checkpoint
# Checkpoints live in the named volumes replay-data (/data/replay) and learner-data
# (/data/learner); `down` keeps them, `down -v` deletes them.
# Compose file format 3.8: accepted by Debian bookworm's docker-compose (1.29) and Compose v2.
version: "3.8"

# Shared by the three services: one image, the configs read-only, time to checkpoint on stop.
x-rmarl: &rmarl
  build:
    context: ..
    dockerfile: deploy/docker/Dockerfile
  image: rmarl:${RMARL_TAG:-latest}
  volumes:
    - ./configs:/etc/rmarl:ro
  init: true               # Docker's tiny init forwards SIGTERM to the binary and reaps.
  stop_grace_period: 60s   # docker stop waits this long for the final checkpoint.
  restart: on-failure

# Each service gets only its own credentials, at /run/secrets/rmarl_* (what the image's
# default command expects).
secrets:
  rmarl_ca: {file: ./credentials/ca.pem}
  rmarl_tokens: {file: ./credentials/tokens.txt}
  rmarl_replay_cert: {file: ./credentials/replay.pem}
  rmarl_replay_key: {file: ./credentials/replay.key}
  rmarl_learner_cert: {file: ./credentials/learner.pem}
  rmarl_learner_key: {file: ./credentials/learner.key}
  rmarl_learner_token: {file: ./credentials/learner.token}
  rmarl_actor_1_cert: {file: ./credentials/actor-1.pem}
  rmarl_actor_1_key: {file: ./credentials/actor-1.key}
  rmarl_actor_1_token: {file: ./credentials/actor-1.token}
  rmarl_actor_2_cert: {file: ./credentials/actor-2.pem}
  rmarl_actor_2_key: {file: ./credentials/actor-2.key}
  rmarl_actor_2_token: {file: ./credentials/actor-2.token}

# The actors' common part: each service below mounts its own certificate, key and token under
# the same names, so the command is the same. The actor id follows from the token's name.
x-actor: &actor
  <<: *rmarl
  command:
    - rmarl-actor
    - --config=/etc/rmarl/${RMARL_CONFIG:-simple_spread.textproto}
    - --replay=replay:50051
    - --learner=learner:50052
    - --tls_cert=/run/secrets/rmarl_actor_cert
    - --tls_key=/run/secrets/rmarl_actor_key
    - --tls_ca=/run/secrets/rmarl_ca
    - --token_file=/run/secrets/rmarl_actor_token
  depends_on:
    - replay
    - learner

services:
  # Replay server: the transition table, rate limiter and its checkpoints.
  replay:
    <<: *rmarl
    command:
      - rmarl-replay
      - --config=/etc/rmarl/${RMARL_CONFIG:-simple_spread.textproto}
      - --listen=0.0.0.0:50051
      - --checkpoint_dir=/data/replay
      - --tls_cert=/run/secrets/rmarl_replay_cert
      - --tls_key=/run/secrets/rmarl_replay_key
      - --tls_ca=/run/secrets/rmarl_ca
      - --tokens_file=/run/secrets/rmarl_tokens
      - --http_listen=0.0.0.0:50061      # Prometheus /metrics (HTTPS, monitor token or cert)
    secrets: [rmarl_ca, rmarl_tokens, rmarl_replay_cert, rmarl_replay_key]
    volumes:
      - ./configs:/etc/rmarl:ro
      - replay-data:/data
    ports:
      - "127.0.0.1:50051:50051"   # For rmarlctl on the host; actors use the compose network.
      - "127.0.0.1:50061:50061"   # /metrics

  # Central learner: samples from the replay server, trains, publishes weights to the actors.
  learner:
    <<: *rmarl
    command:
      - rmarl-learner
      - --config=/etc/rmarl/${RMARL_CONFIG:-simple_spread.textproto}
      - --listen=0.0.0.0:50052
      - --replay=replay:50051
      - --run_dir=/data/learner
      - --tls_cert=/run/secrets/rmarl_learner_cert
      - --tls_key=/run/secrets/rmarl_learner_key
      - --tls_ca=/run/secrets/rmarl_ca
      - --tokens_file=/run/secrets/rmarl_tokens
      - --token_file=/run/secrets/rmarl_learner_token
      - --http_listen=0.0.0.0:50062      # /metrics, the dashboard (/), /api/status (HTTPS)
    secrets: [rmarl_ca, rmarl_tokens, rmarl_learner_cert, rmarl_learner_key, rmarl_learner_token]
    volumes:
      - ./configs:/etc/rmarl:ro
      - learner-data:/data
    ports:
      - "127.0.0.1:50052:50052"
      - "127.0.0.1:50062:50062"   # https://127.0.0.1:50062/ (the dashboard; monitor token)
    # Unhealthy when training stalls while data is ready, or after divergence.
    healthcheck:
      # With the learner's own credential: GetStatus is open to admin and to the learner.
      test: ["CMD", "rmarlctl", "health", "--learner=127.0.0.1:50052", "--timeout_s=5",
             "--tls_cert=/run/secrets/rmarl_learner_cert", "--tls_key=/run/secrets/rmarl_learner_key",
             "--tls_ca=/run/secrets/rmarl_ca", "--token_file=/run/secrets/rmarl_learner_token"]
      interval: 30s
      timeout: 10s
      retries: 4
      start_period: 120s
    depends_on:
      - replay

  # Rollout workers, one service each with its own credentials (no host ports: nothing to
  # clash). Each writes only under the id of its certificate's and token's name.
  actor-1:
    <<: *actor
    secrets:
      - rmarl_ca
      - {source: rmarl_actor_1_cert, target: rmarl_actor_cert}
      - {source: rmarl_actor_1_key, target: rmarl_actor_key}
      - {source: rmarl_actor_1_token, target: rmarl_actor_token}

  actor-2:
    <<: *actor
    secrets:
      - rmarl_ca
      - {source: rmarl_actor_2_cert, target: rmarl_actor_cert}
      - {source: rmarl_actor_2_key, target: rmarl_actor_key}
      - {source: rmarl_actor_2_token, target: rmarl_actor_token}

volumes:
  replay-data:
  learner-data:
