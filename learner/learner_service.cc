#include "learner/learner_service.h"

#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"

#include "rpc/grpc_status.h"

namespace rmarl::learner {

LearnerServiceImpl::LearnerServiceImpl(WeightBoard* weights, StatusBoard* board,
                                       std::function<void(v1::TrainingStatus*)> status,
                                       int max_watch_streams, const Authorizer* auth,
                                       int max_streams_per_caller,
                                       absl::Duration max_stream_lifetime)
    : weights_(weights),
      board_(board),
      status_(std::move(status)),
      watch_streams_("WatchWeights", max_watch_streams, "limits.max_streams_per_method",
                     max_streams_per_caller),
      max_stream_lifetime_(max_stream_lifetime),
      auth_(auth != nullptr ? auth : &open_auth_) {}

namespace {

// The caller if its role may call `method` (and, for an actor, `actor_id` is its own).
absl::StatusOr<Caller> Authorize(const Authorizer& auth, const grpc::ServerContext* context,
                                 RoleSet allowed, absl::string_view method,
                                 std::optional<uint64_t> actor_id = std::nullopt) {
  absl::StatusOr<Caller> caller = auth.Check(context, allowed, method);
  if (caller.ok() && actor_id) {
    if (absl::Status s = auth.CheckActorId(*caller, *actor_id, context ? context->peer() : "");
        !s.ok()) {
      return s;
    }
  }
  return caller;
}

}  // namespace

grpc::Status LearnerServiceImpl::WatchWeights(grpc::ServerContext* context,
                                              const v1::WatchRequest* request,
                                              grpc::ServerWriter<v1::Weights>* writer) {
  absl::StatusOr<Caller> caller =
      Authorize(*auth_, context, Roles(Role::kActor), "WatchWeights", request->actor_id());
  if (!caller.ok()) return ToGrpcStatus(caller.status());
  absl::StatusOr<std::unique_ptr<StreamLimiter::Slot>> slot =
      watch_streams_.Acquire(StreamKey(*caller, context->peer()));
  if (!slot.ok()) return ToGrpcStatus(slot.status());
  uint64_t sent = request->after_version();
  // A subscriber that claims a version beyond ours (a learner restored from an older
  // checkpoint cannot publish one, see learner_server.cc) gets our latest at once.
  if (sent > weights_->version()) sent = 0;
  // Past its lifetime the stream ends with OK, and the subscriber reconnects: no caller keeps
  // a server thread for good.
  const absl::Time end = absl::Now() + max_stream_lifetime_;
  while (!context->IsCancelled() && absl::Now() < end) {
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

grpc::Status LearnerServiceImpl::GetStatus(grpc::ServerContext* context,
                                           const v1::StatusRequest*,
                                           v1::TrainingStatus* response) {
  if (absl::StatusOr<Caller> c =
          Authorize(*auth_, context, Roles(Role::kLearner, Role::kMonitor), "GetStatus");
      !c.ok()) {
    return ToGrpcStatus(c.status());
  }
  status_(response);
  board_->Fill(response->weights_version(), response);
  response->set_unauthenticated_calls(auth_->unauthenticated());
  response->set_permission_denied_calls(auth_->permission_denied());
  return grpc::Status::OK;
}

grpc::Status LearnerServiceImpl::ReportEpisodes(grpc::ServerContext* context,
                                                const v1::EpisodeReport* request,
                                                v1::EpisodeReportAck* response) {
  if (absl::StatusOr<Caller> c = Authorize(*auth_, context, Roles(Role::kActor), "ReportEpisodes",
                                           request->actor_id());
      !c.ok()) {
    return ToGrpcStatus(c.status());
  }
  if (absl::Status s = board_->Report(*request); !s.ok()) return ToGrpcStatus(s);
  if (swap_seconds_ != nullptr) {
    for (int64_t us : request->weight_swap_latency_us()) swap_seconds_->Observe(us / 1e6);
  }
  response->set_accepted(request->episodes_size());
  return grpc::Status::OK;
}

}  // namespace rmarl::learner
