#include "learner/batch.h"

#include <torch/torch.h>

#include "absl/strings/str_cat.h"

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

absl::StatusOr<std::vector<Batch>> SplitRound(const std::vector<ColumnSpec>& specs,
                                              const v1::TransitionColumns& round, int agents,
                                              int64_t batch_size) {
  const std::vector<const v1::Tensor*> tensors = TensorsOf(round);
  const int64_t rows = agents * batch_size;
  if (tensors.size() != specs.size()) {
    return absl::DataLossError(absl::StrCat("the round has ", tensors.size(),
                                            " columns, this schema ", specs.size()));
  }
  for (size_t col = 0; col < specs.size(); ++col) {
    const size_t want = static_cast<size_t>(rows * specs[col].width) * sizeof(float);
    if (tensors[col]->data().size() != want) {
      return absl::DataLossError(absl::StrCat("column ", col, ": ", tensors[col]->data().size(),
                                              " bytes, not ", rows, " rows of width ",
                                              specs[col].width));
    }
  }
  std::vector<Batch> batches;
  for (int k = 0; k < agents; ++k) {
    std::vector<float*> columns;
    for (size_t col = 0; col < specs.size(); ++col) {
      // from_blob needs a non-const pointer; the algorithms only read batches.
      float* base = const_cast<float*>(reinterpret_cast<const float*>(tensors[col]->data().data()));
      columns.push_back(base + k * batch_size * specs[col].width);
    }
    batches.push_back(BatchFromColumns(specs, batch_size, columns));
  }
  return batches;
}

}  // namespace rmarl::learner
