// The learner's serving side: LearnerService over a WeightBoard (the published weights) and a
// StatusBoard (actors, episodes, counters). The training loop (learner_server.h) writes both;
// gRPC threads read them. Thread-safe.
#ifndef RMARL_LEARNER_SERVICE_H_
#define RMARL_LEARNER_SERVICE_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "rmarl/v1/config.pb.h"
#include "rmarl/v1/learner.grpc.pb.h"

namespace rmarl::learner {

// The latest published weights; WatchWeights streams block on it.
class WeightBoard {
 public:
  void Publish(std::shared_ptr<const v1::Weights> weights);
  // Waits until a version above `after` exists, `deadline` passes or Close(); null if none.
  std::shared_ptr<const v1::Weights> WaitNewer(uint64_t after, absl::Time deadline) const;
  uint64_t version() const;
  void Close();

 private:
  mutable absl::Mutex mu_;
  std::shared_ptr<const v1::Weights> latest_ ABSL_GUARDED_BY(mu_);
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
};

// What actors report, kept for the status page.
class StatusBoard {
 public:
  StatusBoard(const v1::ExperimentConfig& config, std::vector<bool> adversary,
              std::vector<std::string> metric_names, size_t episode_window = 200);

  // Validates and records a report; InvalidArgument naming the field on a bad one.
  absl::Status Report(const v1::EpisodeReport& report);
  // A weights stream is held by `actor_id` (also a sign of life).
  void SawActor(uint64_t actor_id);
  // Fills actors, live_actors, teams and the swap latencies; `version` gives policy lag.
  void Fill(uint64_t version, v1::TrainingStatus* status) const;
  uint64_t episodes() const;

 private:
  struct Actor {
    uint64_t incarnation = 0;
    absl::Time last_seen;
    uint64_t env_steps = 0;
    uint64_t episodes = 0;
    uint64_t policy_version = 0;
  };
  const absl::Duration timeout_;
  const std::vector<bool> adversary_;
  const std::vector<std::string> metric_names_;
  const size_t window_;
  mutable absl::Mutex mu_;
  std::map<uint64_t, Actor> actors_ ABSL_GUARDED_BY(mu_);
  std::deque<v1::EpisodeSummary> recent_ ABSL_GUARDED_BY(mu_);
  std::deque<int64_t> latencies_ ABSL_GUARDED_BY(mu_);
  uint64_t episodes_ ABSL_GUARDED_BY(mu_) = 0;
};

class LearnerServiceImpl final : public v1::LearnerService::Service {
 public:
  // `status` fills the training counters (env steps, updates, rates, replay info...).
  LearnerServiceImpl(WeightBoard* weights, StatusBoard* board,
                     std::function<void(v1::TrainingStatus*)> status);

  grpc::Status WatchWeights(grpc::ServerContext* context, const v1::WatchRequest* request,
                            grpc::ServerWriter<v1::Weights>* writer) override;
  grpc::Status GetStatus(grpc::ServerContext* context, const v1::StatusRequest* request,
                         v1::TrainingStatus* response) override;
  grpc::Status ReportEpisodes(grpc::ServerContext* context, const v1::EpisodeReport* request,
                              v1::EpisodeReportAck* response) override;

 private:
  WeightBoard* weights_;
  StatusBoard* board_;
  std::function<void(v1::TrainingStatus*)> status_;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_SERVICE_H_
