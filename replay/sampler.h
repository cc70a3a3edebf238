// Sampler: how a Table picks rows. The table calls it under its own lock, so
// implementations need no synchronization of their own. Uniform sampling with replacement
// is the default; a prioritized sampler (sum-tree over per-row priorities, updated by an
// UpdatePriorities RPC) implements the same three calls without touching the table.
#ifndef RMARL_REPLAY_SAMPLER_H_
#define RMARL_REPLAY_SAMPLER_H_

#include <cstdint>
#include <memory>

#include "envs/rng.h"

namespace rmarl::replay {

class Sampler {
 public:
  virtual ~Sampler() = default;
  // Rows [first_slot, first_slot + n) (modulo capacity) were just written, replacing
  // whatever those slots held.
  virtual void OnInsert(int64_t first_slot, int64_t n) = 0;
  // Writes n slot indices drawn from the `size` live rows, the oldest at slot `oldest`
  // (slots wrap at `capacity`).
  virtual void Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n, envs::Rng& rng,
                      int64_t* slots) = 0;
  // Drops all state (used before a restore).
  virtual void Clear() = 0;
};

class UniformSampler final : public Sampler {
 public:
  void OnInsert(int64_t, int64_t) override {}
  void Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n, envs::Rng& rng,
              int64_t* slots) override {
    for (int64_t k = 0; k < n; ++k) {
      const int64_t offset = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size)));
      const int64_t slot = oldest + offset;
      slots[k] = slot >= capacity ? slot - capacity : slot;
    }
  }
  void Clear() override {}
};

}  // namespace rmarl::replay

#endif  // RMARL_REPLAY_SAMPLER_H_
