#include "codec/chunk_builder.h"

#include <cstring>

namespace rmarl {

std::vector<const float*> StepColumns::InWireOrder() const {
  const ColumnLayout layout(static_cast<int>(obs.size()));
  std::vector<const float*> out(layout.num_columns());
  for (int i = 0; i < layout.num_agents(); ++i) {
    out[layout.obs(i)] = obs[i];
    out[layout.action(i)] = action[i];
    out[layout.reward(i)] = reward[i];
    out[layout.next_obs(i)] = next_obs[i];
  }
  out[layout.done()] = done;
  out[layout.time_limit()] = time_limit;
  return out;
}

ChunkBuilder::ChunkBuilder(const v1::Schema& schema, int k)
    : schema_(schema), specs_(ColumnsOf(schema)), k_(k), columns_(specs_.size()) {}

void ChunkBuilder::AppendStep(const StepColumns& step) {
  const std::vector<const float*> src = step.InWireOrder();
  for (size_t c = 0; c < specs_.size(); ++c) {
    columns_[c].insert(columns_[c].end(), src[c],
                       src[c] + static_cast<size_t>(k_) * specs_[c].width);
  }
  rows_ += k_;
}

v1::TransitionChunk ChunkBuilder::Take(uint64_t policy_version) {
  v1::TransitionChunk chunk;
  *chunk.mutable_schema() = schema_;
  chunk.set_policy_version(policy_version);
  const std::vector<char*> dest = AllocateColumns(schema_, rows_, chunk.mutable_columns());
  for (size_t c = 0; c < specs_.size(); ++c) {
    std::memcpy(dest[c], columns_[c].data(), columns_[c].size() * sizeof(float));
    columns_[c].clear();
  }
  rows_ = 0;
  return chunk;
}

}  // namespace rmarl
