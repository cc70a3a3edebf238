// StatusBoard: what actors report (episodes, env steps, policy versions, weight-swap
// latencies), kept for the training-status RPC. Thread-safe.
#ifndef RMARL_LEARNER_STATUS_BOARD_H_
#define RMARL_LEARNER_STATUS_BOARD_H_

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "rmarl/v1/config.pb.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::learner {

class StatusBoard {
 public:
  StatusBoard(const v1::ExperimentConfig& config, std::vector<bool> adversary,
              std::vector<std::string> metric_names, size_t episode_window = 200);

  // Validates and records a report; InvalidArgument naming the field or the limit on a bad
  // one (more than limits.max_episodes_per_report episodes, a metric the scenario does not
  // have, a non-finite return), RESOURCE_EXHAUSTED when limits.max_tracked_actors live
  // actors are tracked (a dead one's place is reused first).
  absl::Status Report(const v1::EpisodeReport& report) ABSL_LOCKS_EXCLUDED(mu_);
  // A weights stream is held by `actor_id` (also a sign of life).
  void SawActor(uint64_t actor_id) ABSL_LOCKS_EXCLUDED(mu_);
  // Fills actors, live_actors, teams and the swap latencies; `version` gives policy lag.
  void Fill(uint64_t version, v1::TrainingStatus* status) const ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t episodes() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  static constexpr int kMaxLatenciesPerReport = 10'000;
  absl::Status Validate(const v1::EpisodeReport& report) const;
  // True when a new actor fits, expiring the longest-dead one if need be.
  bool MakeRoom(absl::Time now) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  struct Actor {
    uint64_t incarnation = 0;
    absl::Time last_seen;
    uint64_t env_steps = 0;
    uint64_t episodes = 0;
    uint64_t policy_version = 0;
  };
  const absl::Duration timeout_;
  const int max_episodes_;
  const size_t max_actors_;
  const std::vector<bool> adversary_;
  const std::vector<std::string> metric_names_;
  const size_t window_;
  mutable absl::Mutex mu_;
  std::map<uint64_t, Actor> actors_ ABSL_GUARDED_BY(mu_);
  std::deque<v1::EpisodeSummary> recent_ ABSL_GUARDED_BY(mu_);
  std::deque<int64_t> latencies_ ABSL_GUARDED_BY(mu_);
  uint64_t episodes_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_STATUS_BOARD_H_
