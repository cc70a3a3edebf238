#include "learner/weight_board.h"

#include <utility>

namespace rmarl::learner {

void WeightBoard::Publish(std::shared_ptr<const v1::Weights> weights) {
  absl::MutexLock lock(&mu_);
  latest_ = std::move(weights);
}

std::shared_ptr<const v1::Weights> WeightBoard::WaitNewer(uint64_t after,
                                                          absl::Time deadline) const {
  absl::MutexLock lock(&mu_);
  auto ready = [&]() ABSL_SHARED_LOCKS_REQUIRED(mu_) {
    return closed_ || (latest_ != nullptr && latest_->version() > after);
  };
  mu_.AwaitWithDeadline(absl::Condition(&ready), deadline);
  if (latest_ != nullptr && latest_->version() > after) return latest_;
  return nullptr;
}

uint64_t WeightBoard::version() const {
  absl::MutexLock lock(&mu_);
  return latest_ == nullptr ? 0 : latest_->version();
}

void WeightBoard::Close() {
  absl::MutexLock lock(&mu_);
  closed_ = true;
}

}  // namespace rmarl::learner
