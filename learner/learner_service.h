// LearnerServiceImpl: the gRPC LearnerService over a WeightBoard and a StatusBoard (the
// training loop writes both, gRPC threads read them). The handlers can be called directly,
// without a network.
#ifndef RMARL_LEARNER_LEARNER_SERVICE_H_
#define RMARL_LEARNER_LEARNER_SERVICE_H_

#include <functional>

#include "absl/time/time.h"
#include "learner/status_board.h"
#include "learner/weight_board.h"
#include "obs/prometheus.h"
#include "rpc/security.h"
#include "rpc/stream_guard.h"
#include "rmarl/v1/learner.grpc.pb.h"

namespace rmarl::learner {

class LearnerServiceImpl final : public v1::LearnerService::Service {
 public:
  // `status` fills the training counters (env steps, updates, rates, replay info...). At most
  // `max_watch_streams` WatchWeights streams at once (limits.max_streams_per_method).
  // `auth` (null: open) must outlive the service: actors may WatchWeights and ReportEpisodes
  // (under their own actor id); GetStatus is for admin and the learner itself (its health
  // probe runs with the learner's credential) and the monitor role. One caller holds at most
  // `max_streams_per_caller` WatchWeights streams (0: no cap; admin and open mode exempt), and
  // a stream ends after `max_stream_lifetime` (the subscriber reconnects).
  LearnerServiceImpl(WeightBoard* weights, StatusBoard* board,
                     std::function<void(v1::TrainingStatus*)> status, int max_watch_streams = 64,
                     const Authorizer* auth = nullptr, int max_streams_per_caller = 0,
                     absl::Duration max_stream_lifetime = absl::InfiniteDuration());

  grpc::Status WatchWeights(grpc::ServerContext* context, const v1::WatchRequest* request,
                            grpc::ServerWriter<v1::Weights>* writer) override;
  grpc::Status GetStatus(grpc::ServerContext* context, const v1::StatusRequest* request,
                         v1::TrainingStatus* response) override;
  grpc::Status ReportEpisodes(grpc::ServerContext* context, const v1::EpisodeReport* request,
                              v1::EpisodeReportAck* response) override;

  // When set (before serving): every reported weight-swap latency, in seconds.
  void set_swap_latency_histogram(obs::Histogram* h) { swap_seconds_ = h; }

 private:
  WeightBoard* weights_;
  StatusBoard* board_;
  std::function<void(v1::TrainingStatus*)> status_;
  StreamLimiter watch_streams_;
  const absl::Duration max_stream_lifetime_;
  const Authorizer open_auth_;
  const Authorizer* auth_;
  obs::Histogram* swap_seconds_ = nullptr;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_LEARNER_SERVICE_H_
