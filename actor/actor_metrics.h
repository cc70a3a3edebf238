// The actor's optional Prometheus /metrics (rmarl-actor --http_listen): what the loop counts
// (ActorCounters, atomics the loop bumps and the HTTP threads read) plus the writer's and the
// weight subscriber's state. No LibTorch.
#ifndef RMARL_ACTOR_ACTOR_METRICS_H_
#define RMARL_ACTOR_ACTOR_METRICS_H_

#include <atomic>
#include <cstdint>
#include <string>

#include "actor/writer.h"
#include "obs/prometheus.h"

namespace rmarl::actor {

struct ActorCounters {
  std::atomic<uint64_t> env_steps{0};
  std::atomic<uint64_t> episodes{0};
  std::atomic<uint64_t> weight_swaps{0};
  std::atomic<uint64_t> policy_version{0};
  std::atomic<uint64_t> backpressure_waits{0};  // Write calls that waited for the replay server.
  // One batched step of every game: policy forward for each agent, then the env step.
  obs::Histogram step_seconds{obs::Histogram::Exponential(0.00005, 2, 14)};
  obs::Histogram chunk_transitions{obs::Histogram::Exponential(1, 2, 14)};
};

// What the loop knows beside the counters, sampled at scrape time.
struct ActorSnapshot {
  uint64_t actor_id = 0;
  int num_envs = 0;
  WriterStats writer;
  uint64_t latest_version = 0;  // The newest weights the subscriber holds.
  bool weights_connected = false;
};

// The exposition text: every series carries the actor's id as label "actor".
std::string ActorMetricsText(const ActorCounters& c, const ActorSnapshot& s);

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_ACTOR_METRICS_H_
