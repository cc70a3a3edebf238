// EpisodeReporter: sends an actor's finished episodes, its env-step count (a heartbeat) and
// its weight-swap latencies to LearnerService.ReportEpisodes every `interval`, on its own
// thread, so a slow or absent learner never stalls stepping. Reports that fail are kept and
// sent with the next one (at most max_pending episodes; the oldest are dropped and counted).
// Thread-safe.
#ifndef RMARL_ACTOR_EPISODE_REPORTER_H_
#define RMARL_ACTOR_EPISODE_REPORTER_H_

#include <cstdint>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "rpc/channel.h"

namespace rmarl::actor {

class EpisodeReporter {
 public:
  // At most `max_per_report` episodes go in one call (the learner's
  // limits.max_episodes_per_report); `rpc` sets the channel's limits and keepalive.
  EpisodeReporter(std::string learner_address, uint64_t actor_id, uint64_t incarnation,
                  absl::Duration interval = absl::Seconds(1), size_t max_pending = 10'000,
                  size_t max_per_report = 1'000, RpcOptions rpc = {});
  // Sends what is pending (in as many reports as it takes, up to 64, while the learner
  // answers; each bounded by its RPC deadline).
  ~EpisodeReporter();

  void Add(v1::EpisodeSummary episode) ABSL_LOCKS_EXCLUDED(mu_);
  void SetProgress(uint64_t env_steps, uint64_t policy_version) ABSL_LOCKS_EXCLUDED(mu_);
  void AddSwapLatency(int64_t microseconds) ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t dropped() const ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t sent() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Run() ABSL_LOCKS_EXCLUDED(mu_);
  bool SendOnce(v1::LearnerService::Stub& stub) ABSL_LOCKS_EXCLUDED(mu_);
  bool HasPending() const ABSL_LOCKS_EXCLUDED(mu_);

  const std::string address_;
  const uint64_t actor_id_, incarnation_;
  const absl::Duration interval_;
  const size_t max_pending_;
  const size_t max_per_report_;
  const RpcOptions rpc_;
  mutable absl::Mutex mu_;
  std::deque<v1::EpisodeSummary> pending_ ABSL_GUARDED_BY(mu_);
  std::vector<int64_t> latencies_ ABSL_GUARDED_BY(mu_);
  uint64_t env_steps_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t policy_version_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t dropped_ ABSL_GUARDED_BY(mu_) = 0;
  uint64_t sent_ ABSL_GUARDED_BY(mu_) = 0;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_EPISODE_REPORTER_H_
