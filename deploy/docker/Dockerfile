# rmarl service image: rmarl-replay, rmarl-learner, rmarl-actor and rmarlctl in /usr/local/bin.
# Debian bookworm packages only (no pip, no downloads). Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t rmarl:latest .
# The same image runs every role; the command picks it (see deploy/docker-compose.yml and
# deploy/k8s/).

# ---- Build stage: compiler and -dev packages (the list of scripts/setup.sh, less ccache). ----
FROM debian:bookworm AS build
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config \
      libeigen3-dev libabsl-dev libspdlog-dev nlohmann-json3-dev zlib1g-dev \
      libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc \
      libssl-dev libtorch-dev libopenblas0-openmp libjemalloc-dev \
      libcpp-httplib-dev libjs-chart.js \
      libgtest-dev libgmock-dev libbenchmark-dev \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /src
COPY . .
# The top-level CMakeLists.txt has no switch to leave the tests out (GTest and benchmark are
# found unconditionally), so configure everything and build only the four service targets.
# All executables land in /out/bin. JOBS defaults to every core of the build machine.
ARG JOBS=
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_RUNTIME_OUTPUT_DIRECTORY=/out/bin \
 && cmake --build build -j "${JOBS:-$(nproc)}" \
      --target rmarl-replay rmarl-learner rmarl-actor rmarlctl \
 && cd /out/bin \
 && strip --strip-unneeded rmarl-replay rmarl-learner rmarl-actor rmarlctl \
 && sh /src/deploy/docker/collect-runtime.sh /out/runtime /out/bin/*

# ---- Runtime stage: the base image, the binaries and the libraries they load, nothing else. ----
# The libraries are the binaries' ldd closure from the build stage (collect-runtime.sh), not
# packages: libtorch1.13's package dependencies (OpenCV, Qt, GDAL, FFmpeg, ...) made the image
# 1.39 GB. OpenBLAS (libopenblas0-openmp) is in the closure as libblas.so.3 / liblapack.so.3,
# so LibTorch gets it, not the slow reference BLAS.
FROM debian:bookworm
COPY --from=build /out/runtime/lib/ /usr/lib/rmarl/
COPY --from=build /out/runtime/share/chart.min.js /usr/share/javascript/chart.js/chart.min.js
RUN echo /usr/lib/rmarl > /etc/ld.so.conf.d/rmarl.conf && ldconfig

# Unprivileged user (fixed uid/gid 10001 so that k8s runAsUser/fsGroup can name it).
RUN groupadd --system --gid 10001 rmarl \
 && useradd --system --uid 10001 --gid rmarl --home-dir /data --no-create-home \
      --shell /usr/sbin/nologin rmarl \
 && mkdir -p /data /etc/rmarl \
 && chown rmarl:rmarl /data

COPY --from=build /out/bin/rmarl-replay /out/bin/rmarl-learner /out/bin/rmarl-actor \
     /out/bin/rmarlctl /usr/local/bin/
# The shipped experiment configs; a mount on /etc/rmarl (compose, k8s ConfigMap) replaces them.
COPY deploy/configs/ /etc/rmarl/

USER 10001:10001
WORKDIR /data
# Checkpoints: the replay server's (--checkpoint_dir) and the learner's run dir (--run_dir).
VOLUME ["/data"]
# 50051: replay server, 50052: learner; 50061 / 50062: their /metrics (and the dashboard).
EXPOSE 50051 50052 50061 50062
# Exec form, no shell: the binary is PID 1 and gets SIGTERM itself (checkpoint, then exit).
# Default role: a replay server on all interfaces with mutual TLS and tokens (it refuses a
# plaintext listen off loopback); override the command for the others. It expects the files
# of scripts/make-certs.sh where docker-compose mounts its secrets, for example
#   docker run -v $PWD/deploy/credentials/ca.pem:/run/secrets/rmarl_ca:ro ... rmarl
CMD ["rmarl-replay", "--config=/etc/rmarl/simple_spread.textproto", "--listen=0.0.0.0:50051", "--checkpoint_dir=/data/replay", "--tls_cert=/run/secrets/rmarl_replay_cert", "--tls_key=/run/secrets/rmarl_replay_key", "--tls_ca=/run/secrets/rmarl_ca", "--tokens_file=/run/secrets/rmarl_tokens"]
