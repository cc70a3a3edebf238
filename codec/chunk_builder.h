// ChunkBuilder: stages the transitions of K lock-stepped games, step by step, column by
// column, and hands them out as one TransitionChunk. StepColumns names the column pointers of
// one step, so callers never compute a column index: the actor appends them to a chunk, the
// single-process trainer views them in place. Not thread-safe.
#ifndef RMARL_CODEC_CHUNK_BUILDER_H_
#define RMARL_CODEC_CHUNK_BUILDER_H_

#include <cstdint>
#include <vector>

#include "codec/columnar.h"
#include "rmarl/v1/transition.pb.h"

namespace rmarl {

// One step of K games: per agent K rows of each column (obs [K, obs_dim], action [K, 5],
// reward [K], next_obs [K, obs_dim]), then done [K] and time_limit [K].
struct StepColumns {
  std::vector<const float*> obs, action, reward, next_obs;  // Per agent.
  const float* done = nullptr;
  const float* time_limit = nullptr;

  explicit StepColumns(int num_agents)
      : obs(num_agents), action(num_agents), reward(num_agents), next_obs(num_agents) {}
  // The pointers in ColumnsOf() order.
  std::vector<const float*> InWireOrder() const;
};

class ChunkBuilder {
 public:
  // k: games per step (rows appended per step).
  ChunkBuilder(const v1::Schema& schema, int k);

  void AppendStep(const StepColumns& step);
  int64_t rows() const { return rows_; }
  // The staged rows as a chunk (schema, policy_version, columns); the builder is empty after.
  v1::TransitionChunk Take(uint64_t policy_version);

 private:
  v1::Schema schema_;
  std::vector<ColumnSpec> specs_;
  int k_;
  int64_t rows_ = 0;
  std::vector<std::vector<float>> columns_;
};

}  // namespace rmarl

#endif  // RMARL_CODEC_CHUNK_BUILDER_H_
