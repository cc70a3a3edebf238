#include "learner/learner_service.h"

#include <utility>

#include "rpc/grpc_status.h"

namespace rmarl::learner {

LearnerServiceImpl::LearnerServiceImpl(WeightBoard* weights, StatusBoard* board,
                                       std::function<void(v1::TrainingStatus*)> status,
                                       int max_watch_streams)
    : weights_(weights),
      board_(board),
      status_(std::move(status)),
      watch_streams_("WatchWeights", max_watch_streams, "limits.max_streams_per_method") {}

grpc::Status LearnerServiceImpl::WatchWeights(grpc::ServerContext* context,
                                              const v1::WatchRequest* request,
                                              grpc::ServerWriter<v1::Weights>* writer) {
  absl::StatusOr<std::unique_ptr<StreamLimiter::Slot>> slot = watch_streams_.Acquire();
  if (!slot.ok()) return ToGrpcStatus(slot.status());
  uint64_t sent = request->after_version();
  // A subscriber that claims a version beyond ours (a learner restored from an older
  // checkpoint cannot publish one, see learner_server.cc) gets our latest at once.
  if (sent > weights_->version()) sent = 0;
  while (!context->IsCancelled()) {
    std::shared_ptr<const v1::Weights> w =
        weights_->WaitNewer(sent, absl::Now() + absl::Milliseconds(500));
    board_->SawActor(request->actor_id());
    if (w == nullptr) {
      if (context->IsCancelled()) break;
      continue;
    }
    if (!writer->Write(*w)) break;
    sent = w->version();
  }
  return grpc::Status::OK;
}

grpc::Status LearnerServiceImpl::GetStatus(grpc::ServerContext*, const v1::StatusRequest*,
                                           v1::TrainingStatus* response) {
  status_(response);
  board_->Fill(response->weights_version(), response);
  return grpc::Status::OK;
}

grpc::Status LearnerServiceImpl::ReportEpisodes(grpc::ServerContext*,
                                                const v1::EpisodeReport* request,
                                                v1::EpisodeReportAck* response) {
  if (absl::Status s = board_->Report(*request); !s.ok()) return ToGrpcStatus(s);
  response->set_accepted(request->episodes_size());
  return grpc::Status::OK;
}

}  // namespace rmarl::learner
