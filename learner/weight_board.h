// WeightBoard: the latest published policy weights. The training loop publishes; the
// WatchWeights streams (gRPC threads) wait on it for a newer version. Thread-safe.
#ifndef RMARL_LEARNER_WEIGHT_BOARD_H_
#define RMARL_LEARNER_WEIGHT_BOARD_H_

#include <cstdint>
#include <memory>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::learner {

class WeightBoard {
 public:
  void Publish(std::shared_ptr<const v1::Weights> weights) ABSL_LOCKS_EXCLUDED(mu_);
  // Waits until a version above `after` exists, `deadline` passes or Close(); null if none.
  std::shared_ptr<const v1::Weights> WaitNewer(uint64_t after, absl::Time deadline) const
      ABSL_LOCKS_EXCLUDED(mu_);
  uint64_t version() const ABSL_LOCKS_EXCLUDED(mu_);
  void Close() ABSL_LOCKS_EXCLUDED(mu_);

 private:
  mutable absl::Mutex mu_;
  std::shared_ptr<const v1::Weights> latest_ ABSL_GUARDED_BY(mu_);
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_WEIGHT_BOARD_H_
