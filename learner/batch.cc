#include "learner/batch.h"

#include <torch/torch.h>

namespace rmarl::learner {

Batch BatchFromColumns(const std::vector<ColumnSpec>& specs, int64_t rows,
                       const std::vector<float*>& columns) {
  auto column = [&](size_t c) {
    return specs[c].width == 1 ? torch::from_blob(columns[c], {rows})
                               : torch::from_blob(columns[c], {rows, specs[c].width});
  };
  const ColumnLayout layout = *ColumnLayout::OfColumns(specs.size());  // From ColumnsOf().
  Batch b;
  for (int i = 0; i < layout.num_agents(); ++i) {
    b.agents.push_back({column(layout.obs(i)), column(layout.action(i)), column(layout.reward(i)),
                        column(layout.next_obs(i))});
  }
  b.done = column(layout.done());
  return b;
}

}  // namespace rmarl::learner
