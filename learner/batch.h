// Batch: a joint minibatch as tensors, the algorithms' input. Built from sampled columnar
// bytes without per-transition copies (torch::from_blob over the replay's buffers) or by tests.
#ifndef RMARL_LEARNER_BATCH_H_
#define RMARL_LEARNER_BATCH_H_

#include <torch/types.h>

#include <vector>

#include "codec/columnar.h"

namespace rmarl::learner {

struct AgentBatch {
  torch::Tensor obs;       // [B, obs_dim] float32.
  torch::Tensor action;    // [B, action_dim]: the executed (soft) action.
  torch::Tensor reward;    // [B]: the reward the agent saw (with model error).
  torch::Tensor next_obs;  // [B, obs_dim].
};

struct Batch {
  std::vector<AgentBatch> agents;
  torch::Tensor done;  // [B], 0 or 1 (always 0 in MPE: bootstrap through the time limit).
  int64_t size() const { return done.size(0); }
};

// Wraps columnar float32 buffers (one per ColumnsOf() column, `rows` transitions each) as a
// Batch, without copying: the tensors alias `columns`, which must outlive the Batch.
Batch BatchFromColumns(const std::vector<ColumnSpec>& specs, int64_t rows,
                       const std::vector<float*>& columns);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_BATCH_H_
