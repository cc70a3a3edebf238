// Sampler: how a Table picks rows. The table calls it under its own lock, so
// implementations need no synchronization of their own. Uniform sampling with replacement
// is the default; TableOptions::make_sampler installs another (PrioritizedSampler below)
// without touching the table.
#ifndef RMARL_REPLAY_SAMPLER_H_
#define RMARL_REPLAY_SAMPLER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "base/rng.h"

namespace rmarl::replay {

class Sampler {
 public:
  virtual ~Sampler() = default;
  // Rows [first_slot, first_slot + n) (modulo capacity) were just written, replacing
  // whatever those slots held.
  virtual void OnInsert(int64_t first_slot, int64_t n) = 0;
  // Writes n slot indices drawn from the `size` live rows, the oldest at slot `oldest`
  // (slots wrap at `capacity`).
  virtual void Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n, Rng& rng,
                      int64_t* slots) = 0;
  // Drops all state (used before a restore).
  virtual void Clear() = 0;

  // For ReplayInfo.sampler.
  virtual std::string Describe() const = 0;

  // Priorities, for samplers that have them (the table refuses UpdatePriorities otherwise).
  virtual bool prioritized() const { return false; }
  // Sets the priority of the live row at `slot`; `priority` is finite and >= 0.
  virtual void SetPriority(int64_t /*slot*/, double /*priority*/) {}
  // Ends one UpdatePriorities call (the SetPriority calls since the last end).
  virtual void EndPriorityUpdate() {}
  // The probability that one draw from `size` live rows picks `slot`.
  virtual double Probability(int64_t /*slot*/, int64_t size) const {
    return 1.0 / static_cast<double>(size);
  }
};

class UniformSampler final : public Sampler {
 public:
  void OnInsert(int64_t, int64_t) override {}
  void Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n, Rng& rng,
              int64_t* slots) override {
    for (int64_t k = 0; k < n; ++k) {
      const int64_t offset = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size)));
      const int64_t slot = oldest + offset;
      slots[k] = slot >= capacity ? slot - capacity : slot;
    }
  }
  void Clear() override {}
  std::string Describe() const override { return "uniform"; }
};

// Proportional prioritized sampling: P(slot) = w(slot) / sum w, w = priority^exponent, over a
// sum-tree (O(log capacity) per draw and per update). A new row gets the largest priority
// set so far (1 initially), so it is sampled at least once soon. Slots never written have
// weight 0 and are never drawn; when every live weight is 0 it falls back to uniform.
class PrioritizedSampler final : public Sampler {
 public:
  PrioritizedSampler(int64_t capacity, double exponent);

  void OnInsert(int64_t first_slot, int64_t n) override;
  void Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n, Rng& rng,
              int64_t* slots) override;
  void Clear() override;
  std::string Describe() const override;
  bool prioritized() const override { return true; }
  // New rows get the largest priority of the latest UpdatePriorities call with a positive
  // one (1 before any): a single outlier (1e100) then raises only the rows inserted until
  // the next call, not every row for the rest of the run, as "the largest ever" would.
  void SetPriority(int64_t slot, double priority) override;
  void EndPriorityUpdate() override;
  double Probability(int64_t slot, int64_t size) const override;

  double exponent() const { return exponent_; }

 private:
  void SetWeight(int64_t slot, double weight);

  const int64_t capacity_;
  const double exponent_;
  int64_t leaves_ = 1;        // Power of two >= capacity.
  std::vector<double> tree_;  // Heap layout: node k has children 2k and 2k+1; leaves at leaves_.
  double max_priority_ = 1;  // What new rows get.
  double batch_max_ = 0;     // The largest priority of the call in progress.
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_SAMPLER_H_
