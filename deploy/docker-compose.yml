# rmarl on one Docker host: a replay server, a learner and N actors on the compose network.
#   docker-compose -f deploy/docker-compose.yml up --build --scale actor=4
#   RMARL_CONFIG=simple_tag.textproto docker-compose -f deploy/docker-compose.yml up -d
#   docker-compose -f deploy/docker-compose.yml exec learner \
#       rmarlctl status --learner=127.0.0.1:50052 --replay=replay:50051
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

services:
  # Replay server: the transition table, rate limiter and its checkpoints.
  replay:
    <<: *rmarl
    command:
      - rmarl-replay
      - --config=/etc/rmarl/${RMARL_CONFIG:-simple_spread.textproto}
      - --listen=0.0.0.0:50051
      - --checkpoint_dir=/data/replay
    volumes:
      - ./configs:/etc/rmarl:ro
      - replay-data:/data
    ports:
      - "127.0.0.1:50051:50051"   # For rmarlctl on the host; actors use the compose network.

  # Central learner: samples from the replay server, trains, publishes weights to the actors.
  learner:
    <<: *rmarl
    command:
      - rmarl-learner
      - --config=/etc/rmarl/${RMARL_CONFIG:-simple_spread.textproto}
      - --listen=0.0.0.0:50052
      - --replay=replay:50051
      - --run_dir=/data/learner
    volumes:
      - ./configs:/etc/rmarl:ro
      - learner-data:/data
    ports:
      - "127.0.0.1:50052:50052"
    # Unhealthy when training stalls while data is ready, or after divergence.
    healthcheck:
      test: ["CMD", "rmarlctl", "health", "--learner=127.0.0.1:50052", "--timeout_s=5"]
      interval: 30s
      timeout: 10s
      retries: 4
      start_period: 120s
    depends_on:
      - replay

  # Rollout workers: stateless, any number (--scale actor=N). No container_name and no host
  # ports so that replicas do not clash; each derives its actor id from its hostname.
  actor:
    <<: *rmarl
    command:
      - rmarl-actor
      - --config=/etc/rmarl/${RMARL_CONFIG:-simple_spread.textproto}
      - --replay=replay:50051
      - --learner=learner:50052
    depends_on:
      - replay
      - learner

volumes:
  replay-data:
  learner-data:
