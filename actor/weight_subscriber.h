// WeightSubscriber: holds a LearnerService.WatchWeights stream on its own thread and keeps the
// newest weights it received. The actor takes them between steps (Newer), so a swap is atomic
// with respect to env steps. When the learner is away the subscriber reconnects with backoff
// and jitter, asking for versions after the one it has; the actor keeps acting meanwhile.
// Thread-safe.
#ifndef RMARL_ACTOR_WEIGHT_SUBSCRIBER_H_
#define RMARL_ACTOR_WEIGHT_SUBSCRIBER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "grpcpp/client_context.h"
#include "rmarl/v1/learner.grpc.pb.h"
#include "rpc/channel.h"

namespace rmarl::actor {

class WeightSubscriber {
 public:
  WeightSubscriber(std::string learner_address, uint64_t actor_id,
                   absl::Duration stream_lifetime = absl::Minutes(30), RpcOptions rpc = {});
  ~WeightSubscriber();

  // The newest weights received, if their version is above `version`; else null.
  std::shared_ptr<const v1::Weights> Newer(uint64_t version) const ABSL_LOCKS_EXCLUDED(mu_);
  // Waits (bounded) for any weights; false on timeout.
  bool WaitForFirst(absl::Duration timeout) const ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t latest_version() const ABSL_LOCKS_EXCLUDED(mu_);
  bool connected() const ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Run() ABSL_LOCKS_EXCLUDED(mu_);

  const std::string address_;
  const uint64_t actor_id_;
  const absl::Duration stream_lifetime_;
  const RpcOptions rpc_;
  mutable absl::Mutex mu_;
  std::shared_ptr<const v1::Weights> latest_ ABSL_GUARDED_BY(mu_);
  bool connected_ ABSL_GUARDED_BY(mu_) = false;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  grpc::ClientContext* context_ ABSL_GUARDED_BY(mu_) = nullptr;
  std::thread thread_;
};

}  // namespace rmarl::actor

#endif  // RMARL_ACTOR_WEIGHT_SUBSCRIBER_H_
