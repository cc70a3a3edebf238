#include "replay/sampler.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace rmarl::replay {

PrioritizedSampler::PrioritizedSampler(int64_t capacity, double exponent)
    : capacity_(capacity), exponent_(exponent) {
  while (leaves_ < capacity_) leaves_ *= 2;
  tree_.assign(static_cast<size_t>(2 * leaves_), 0.0);
}

void PrioritizedSampler::SetWeight(int64_t slot, double weight) {
  int64_t node = leaves_ + slot;
  tree_[node] = weight;
  // Parents are recomputed as sums (not adjusted by deltas), so no rounding drift builds up.
  for (node /= 2; node >= 1; node /= 2) tree_[node] = tree_[2 * node] + tree_[2 * node + 1];
}

void PrioritizedSampler::OnInsert(int64_t first_slot, int64_t n) {
  const double weight = std::pow(max_priority_, exponent_);
  for (int64_t k = 0; k < n; ++k) {
    int64_t slot = first_slot + k;
    if (slot >= capacity_) slot -= capacity_;
    SetWeight(slot, weight);
  }
}

void PrioritizedSampler::Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n,
                                Rng& rng, int64_t* slots) {
  const double total = tree_[1];
  if (!(total > 0)) {  // Every live priority is 0: uniform.
    UniformSampler().Sample(oldest, size, capacity, n, rng, slots);
    return;
  }
  for (int64_t k = 0; k < n; ++k) {
    double u = rng.Uniform() * total;
    int64_t node = 1;
    while (node < leaves_) {
      const double left = tree_[2 * node];
      if (u < left || tree_[2 * node + 1] <= 0) {
        node = 2 * node;
      } else {
        u -= left;
        node = 2 * node + 1;
      }
    }
    // Only subtrees of positive weight are entered (left when u < left or the right one is
    // empty), so the leaf is a written row even when rounding leaves u >= a node's sum.
    slots[k] = node - leaves_;
  }
}

void PrioritizedSampler::Clear() {
  std::fill(tree_.begin(), tree_.end(), 0.0);
  max_priority_ = 1;
  batch_max_ = 0;
}

void PrioritizedSampler::SetPriority(int64_t slot, double priority) {
  batch_max_ = std::max(batch_max_, priority);
  SetWeight(slot, std::pow(priority, exponent_));
}

void PrioritizedSampler::EndPriorityUpdate() {
  if (batch_max_ > 0) max_priority_ = batch_max_;
  batch_max_ = 0;
}

double PrioritizedSampler::Probability(int64_t slot, int64_t size) const {
  return tree_[1] > 0 ? tree_[leaves_ + slot] / tree_[1] : 1.0 / static_cast<double>(size);
}

std::string PrioritizedSampler::Describe() const {
  return absl::StrCat("prioritized (exponent ", exponent_, ")");
}

}  // namespace rmarl::replay
