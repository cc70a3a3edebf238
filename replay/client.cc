#include "replay/client.h"

#include "rpc/grpc_status.h"

namespace rmarl::replay {

ReplayClient::ReplayClient(const std::string& address, const RpcOptions& rpc)
    : security_(rpc.security),
      channel_(MakeChannel(address, rpc)),
      stub_(v1::ReplayService::NewStub(channel_)) {}

absl::StatusOr<v1::ReplayInfo> ReplayClient::Info(absl::Duration timeout) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
  v1::ReplayInfo info;
  grpc::Status s = stub_->Info(&context, v1::InfoRequest(), &info);
  if (!s.ok()) return WithTransportHint(FromGrpcStatus(s), security_);
  return info;
}

absl::StatusOr<v1::CheckpointInfo> ReplayClient::Checkpoint(absl::Duration timeout) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
  v1::CheckpointInfo info;
  grpc::Status s = stub_->Checkpoint(&context, v1::CheckpointRequest(), &info);
  if (!s.ok()) return WithTransportHint(FromGrpcStatus(s), security_);
  return info;
}

absl::StatusOr<v1::UpdatePrioritiesResponse> ReplayClient::UpdatePriorities(
    const std::vector<uint64_t>& keys, const std::vector<double>& priorities,
    absl::Duration timeout) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + timeout));
  v1::UpdatePrioritiesRequest request;
  request.mutable_keys()->Assign(keys.begin(), keys.end());
  request.mutable_priorities()->Assign(priorities.begin(), priorities.end());
  v1::UpdatePrioritiesResponse response;
  grpc::Status s = stub_->UpdatePriorities(&context, request, &response);
  if (!s.ok()) return FromGrpcStatus(s);
  return response;
}

absl::Status ReplayClient::WaitReady(absl::Duration timeout) {
  const absl::Time deadline = absl::Now() + timeout;
  if (!channel_->WaitForConnected(absl::ToChronoTime(deadline))) {
    return absl::UnavailableError("replay server did not become reachable in time");
  }
  return Info(deadline - absl::Now()).status();
}

}  // namespace rmarl::replay
