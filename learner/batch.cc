#include "learner/batch.h"

#include <torch/torch.h>

namespace rmarl::learner {

Batch BatchFromColumns(const std::vector<ColumnSpec>& specs, int64_t rows,
                       const std::vector<float*>& columns) {
  auto column = [&](size_t c) {
    return specs[c].width == 1 ? torch::from_blob(columns[c], {rows})
                               : torch::from_blob(columns[c], {rows, specs[c].width});
  };
  const size_t agents = (specs.size() - 2) / 4;  // Per agent 4 columns, then done, time_limit.
  Batch b;
  for (size_t i = 0; i < agents; ++i) {
    b.agents.push_back({column(4 * i), column(4 * i + 1), column(4 * i + 2), column(4 * i + 3)});
  }
  b.done = column(4 * agents);
  return b;
}

}  // namespace rmarl::learner
