// The rollout worker's loop (rmarl-actor): K games in a VectorEnv (reward uncertainty applied
// here: it is the environment's model error), one batched policy forward per agent per step,
// transitions written in chunks to the replay server, weights swapped between steps, episode
// summaries and a heartbeat reported to the learner.
#ifndef RMARL_ACTOR_ACTOR_H_
#define RMARL_ACTOR_ACTOR_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "actor/game_batch.h"
#include "actor/writer.h"
#include "rpc/security.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::actor {

struct ActorOptions {
  v1::ExperimentConfig config;
  std::string replay_address;
  std::string learner_address;
  uint64_t actor_id = 1;
  int num_envs = 0;                                     // 0: config.actors.envs_per_actor.
  uint64_t seed = 0;                                    // 0: derived from config.seed and actor_id.
  int64_t max_env_steps = 0;                            // 0: until stopped.
  absl::Duration startup_timeout = absl::Seconds(120);  // For the replay server to answer.
  absl::Duration first_weights_wait = absl::Seconds(10);
  absl::Duration flush_timeout = absl::Seconds(10);  // On stop: for unacked chunks.
  const std::atomic<bool>* stop = nullptr;
  ClientSecurity security;  // TLS and the actor's token on every channel.
  // Prometheus /metrics on this address (empty: none), secured by config.security as the
  // servers' HTTP ports are; the bound port is written to http_port_file when set.
  std::string http_listen;
  std::string http_port_file;
  // The games to step (num_envs games, the actor's seed); unset: the config's built-in
  // scenario in a VectorEnv. rmarl.Actor passes its Python games here. Their info must give
  // the config's schema (SchemaFor).
  std::function<absl::StatusOr<std::unique_ptr<GameBatch>>(int num_envs, uint64_t seed)>
      make_games;
};

struct ActorResult {
  uint64_t env_steps = 0;
  uint64_t episodes = 0;
  uint64_t weight_swaps = 0;
  uint64_t policy_version = 0;
  WriterStats writer;
  bool flushed = false;  // Every chunk was acked before exit.
  double loop_seconds = 0;  // From the first step to the end of the flush (no start-up).
};

// Runs until options.stop, max_env_steps, or a permanent error: FailedPrecondition when the
// config's schema differs from the replay server's (naming the field), Unavailable when the
// replay server does not answer within startup_timeout, the writer's error when the server
// refuses chunks.
absl::StatusOr<ActorResult> RunActor(const ActorOptions& options);

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_ACTOR_H_
