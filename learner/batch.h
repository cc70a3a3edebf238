// Batch: a joint minibatch as tensors, the algorithms' input. Built from sampled columnar
// bytes without per-transition copies (torch::from_blob over the replay's buffers) or by tests.
#ifndef RMARL_LEARNER_BATCH_H_
#define RMARL_LEARNER_BATCH_H_

#include <torch/types.h>

#include <vector>

#include "absl/status/statusor.h"
#include "codec/columnar.h"
#include "rmarl/v1/replay.pb.h"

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

// Splits one update round (agents * batch_size sampled rows of `specs`' columns) into one
// Batch per agent: agent k learns from rows [k * batch_size, (k + 1) * batch_size). The
// batches alias `round`, which must outlive them. DataLoss when a column's byte size is not
// agents * batch_size rows of its width.
absl::StatusOr<std::vector<Batch>> SplitRound(const std::vector<ColumnSpec>& specs,
                                              const v1::TransitionColumns& round, int agents,
                                              int64_t batch_size);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_BATCH_H_
