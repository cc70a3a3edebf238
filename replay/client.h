// ReplayClient: the one client-side wrapper of ReplayService (used by actors, the learner,
// rmarlctl, tests and benchmarks). Every unary call has a deadline. Thread-safe (the stub is).
#ifndef RMARL_REPLAY_CLIENT_H_
#define RMARL_REPLAY_CLIENT_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "grpcpp/channel.h"
#include "rmarl/v1/replay.grpc.pb.h"
#include "rpc/channel.h"

namespace rmarl::replay {

class ReplayClient {
 public:
  explicit ReplayClient(const std::string& address, const RpcOptions& rpc = RpcOptions());

  absl::StatusOr<v1::ReplayInfo> Info(absl::Duration timeout = absl::Seconds(5));
  absl::StatusOr<v1::CheckpointInfo> Checkpoint(absl::Duration timeout = absl::Seconds(60));
  absl::StatusOr<v1::UpdatePrioritiesResponse> UpdatePriorities(
      const std::vector<uint64_t>& keys, const std::vector<double>& priorities,
      absl::Duration timeout = absl::Seconds(5));
  // Waits until the server answers Info or the timeout passes (Unavailable then).
  absl::Status WaitReady(absl::Duration timeout);

  v1::ReplayService::Stub& stub() { return *stub_; }

 private:
  ClientSecurity security_;  // For the hint on a transport mismatch.
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::ReplayService::Stub> stub_;
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_CLIENT_H_
