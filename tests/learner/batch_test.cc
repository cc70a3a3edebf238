// A sampled round split into per-agent batches that alias the replay's bytes.
#include "learner/batch.h"

#include <torch/torch.h>

#include <cstring>

#include "config/config.h"
#include "envs/scenario.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

// A round of `rows` rows where every value of row r is r (in every column).
v1::TransitionColumns Round(const v1::Schema& schema, int64_t rows) {
  v1::TransitionColumns columns;
  const std::vector<ColumnSpec> specs = ColumnsOf(schema);
  const std::vector<char*> cols = AllocateColumns(schema, rows, &columns);
  for (size_t c = 0; c < cols.size(); ++c) {
    for (int64_t r = 0; r < rows; ++r) {
      const float v = static_cast<float>(r);
      for (int j = 0; j < specs[c].width; ++j) {
        std::memcpy(cols[c] + (r * specs[c].width + j) * sizeof(float), &v, sizeof(float));
      }
    }
  }
  return columns;
}

TEST(SplitRoundTest, AgentKGetsRowsKBToKPlusOneB) {
  const v1::Schema schema = SchemaOf((*envs::CreateScenario("simple_push"))->info());  // 2 agents.
  const std::vector<ColumnSpec> specs = ColumnsOf(schema);
  const v1::TransitionColumns round = Round(schema, 2 * 3);
  absl::StatusOr<std::vector<Batch>> batches = SplitRound(specs, round, 2, 3);
  ASSERT_TRUE(batches.ok()) << batches.status();
  ASSERT_EQ(batches->size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const Batch& b = (*batches)[k];
    EXPECT_EQ(b.size(), 3);
    ASSERT_EQ(b.agents.size(), 2u);
    for (int64_t r = 0; r < 3; ++r) {
      const float want = static_cast<float>(k * 3 + r);
      EXPECT_EQ(b.done[r].item<float>(), want);
      for (const AgentBatch& a : b.agents) {
        EXPECT_EQ(a.obs[r][0].item<float>(), want);
        EXPECT_EQ(a.next_obs[r][a.next_obs.size(1) - 1].item<float>(), want);
        EXPECT_EQ(a.reward[r].item<float>(), want);
        EXPECT_EQ(a.action[r][0].item<float>(), want);
      }
    }
  }
  // No copy: the first agent's observations start at the round's own bytes.
  EXPECT_EQ((*batches)[0].agents[0].obs.data_ptr(),
            static_cast<const void*>(TensorsOf(round)[0]->data().data()));
}

TEST(SplitRoundTest, AColumnOfTheWrongSizeIsDataLossNamingIt) {
  const v1::Schema schema = SchemaOf((*envs::CreateScenario("simple_push"))->info());
  const std::vector<ColumnSpec> specs = ColumnsOf(schema);
  v1::TransitionColumns round = Round(schema, 5);  // Not 2 x 3 rows.
  absl::StatusOr<std::vector<Batch>> batches = SplitRound(specs, round, 2, 3);
  EXPECT_EQ(batches.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(batches.status().message(), ::testing::HasSubstr("column 0"));
}

}  // namespace
}  // namespace rmarl::learner
