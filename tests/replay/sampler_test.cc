#include "replay/sampler.h"

#include <cmath>
#include <vector>

#include "config/config.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "replay/server.h"
#include "replay/table.h"
#include "tests/replay/test_util.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::replay {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

// Inserts `rows` rows whose values are their global indices, from `first`.
void PutRows(Table& table, uint64_t seq, int64_t rows, float first) {
  const v1::TransitionChunk chunk = MakeChunk(table.options().schema, 1, seq, rows, first);
  ASSERT_TRUE(table.Insert({1, 1, seq}, false, View(chunk), Soon()).ok());
}

TEST(PrioritizedSamplerTest, DrawsInProportionToPriorityToTheExponent) {
  constexpr int kSlots = 8;
  constexpr int kDraws = 400'000;
  PrioritizedSampler sampler(kSlots, /*exponent=*/0.5);
  sampler.OnInsert(0, kSlots);
  std::vector<double> weight(kSlots);
  double total = 0;
  for (int s = 0; s < kSlots; ++s) {
    sampler.SetPriority(s, (s + 1) * (s + 1));  // Weight (s + 1)^2^0.5 = s + 1.
    weight[s] = s + 1;
    total += weight[s];
  }
  double probability_sum = 0;
  for (int s = 0; s < kSlots; ++s) {
    EXPECT_NEAR(sampler.Probability(s, kSlots), weight[s] / total, 1e-15);
    probability_sum += sampler.Probability(s, kSlots);
  }
  EXPECT_NEAR(probability_sum, 1, 1e-15);
  Rng rng(3, 1);
  std::vector<int64_t> slots(kDraws);
  sampler.Sample(0, kSlots, kSlots, kDraws, rng, slots.data());
  std::vector<int> counts(kSlots, 0);
  for (int64_t s : slots) ++counts[s];
  double chi2 = 0;
  for (int s = 0; s < kSlots; ++s) {
    const double expected = kDraws * weight[s] / total;
    chi2 += (counts[s] - expected) * (counts[s] - expected) / expected;
  }
  EXPECT_LT(chi2, 24.32);  // 7 degrees of freedom: P(chi2 > 24.32) = 0.001.
}

TEST(PrioritizedSamplerTest, NewRowsGetTheLargestPriorityAndZeroRowsAreNeverDrawn) {
  PrioritizedSampler sampler(4, 1.0);
  sampler.OnInsert(0, 2);  // Slots 2 and 3 never written: weight 0.
  sampler.SetPriority(0, 5);
  sampler.SetPriority(1, 0);
  sampler.EndPriorityUpdate();
  sampler.OnInsert(2, 1);  // Gets 5, the largest of the latest update.
  EXPECT_DOUBLE_EQ(sampler.Probability(2, 3), 0.5);
  EXPECT_DOUBLE_EQ(sampler.Probability(1, 3), 0);
  Rng rng(1, 1);
  std::vector<int64_t> slots(10'000);
  sampler.Sample(0, 3, 4, 10'000, rng, slots.data());
  for (int64_t s : slots) ASSERT_TRUE(s == 0 || s == 2) << s;
  // Every live priority 0: uniform over the live rows.
  sampler.SetPriority(0, 0);
  sampler.SetPriority(2, 0);
  EXPECT_DOUBLE_EQ(sampler.Probability(1, 3), 1.0 / 3);
  sampler.Sample(0, 3, 4, 3000, rng, slots.data());
  std::vector<int> counts(4, 0);
  for (int k = 0; k < 3000; ++k) ++counts[slots[k]];
  EXPECT_GT(counts[1], 800);
  EXPECT_EQ(counts[3], 0);
  sampler.Clear();
  sampler.OnInsert(0, 1);
  EXPECT_DOUBLE_EQ(sampler.Probability(0, 1), 1.0);
}

TableOptions PrioritizedTable(int64_t capacity, double exponent) {
  TableOptions o = SmallTable(capacity);
  o.make_sampler = [exponent](int64_t cap) -> std::unique_ptr<Sampler> {
    return std::make_unique<PrioritizedSampler>(cap, exponent);
  };
  return o;
}

TEST(PrioritizedSamplerTest, OneHugePriorityDoesNotRaiseEveryLaterRow) {
  PrioritizedSampler sampler(8, 1.0);
  sampler.OnInsert(0, 2);
  sampler.SetPriority(0, 1e100);  // One outlier...
  sampler.EndPriorityUpdate();
  sampler.OnInsert(2, 1);  // ...raises the rows inserted until the next update,
  EXPECT_NEAR(sampler.Probability(2, 3), 0.5, 1e-12);
  sampler.SetPriority(1, 2);  // ...and no row after it: the next update's largest is 2.
  sampler.SetPriority(2, 2);
  sampler.EndPriorityUpdate();
  sampler.OnInsert(3, 1);
  // Row 3 has priority 2 (weight 2 of a total 1e100 + 6), not 1e100.
  EXPECT_LT(sampler.Probability(3, 4), 1e-90);
  // An update whose priorities are all 0 leaves the new-row priority where it was (2).
  sampler.SetPriority(1, 0);
  sampler.EndPriorityUpdate();
  sampler.SetPriority(0, 1);  // The outlier corrected.
  sampler.EndPriorityUpdate();
  sampler.OnInsert(4, 1);     // Priority 1: row 0 (1), row 2 (2), row 3 (2), row 4 (1).
  EXPECT_DOUBLE_EQ(sampler.Probability(4, 5), 1.0 / 6);
}

TEST(PrioritizedTableTest, KeysNameRowsAndStaleKeysAreCountedAfterEviction) {
  auto table = *Table::Create(PrioritizedTable(10, 1.0));
  PutRows(*table, 0, 10, 0);
  Batch batch(table->columns(), 10);
  SampledKeys keys;
  ASSERT_TRUE(table->Sample(10, Soon(), batch.ptrs, nullptr, &keys).ok());
  ASSERT_EQ(keys.keys.size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(static_cast<float>(keys.keys[k]), batch.RowValue(k));
    EXPECT_DOUBLE_EQ(keys.probabilities[k], 0.1);
  }
  PutRows(*table, 1, 4, 10);  // Rows 0..3 evicted; rows 10..13 in their slots.
  absl::StatusOr<UpdatePrioritiesResult> r = table->UpdatePriorities({2, 3, 4, 12}, {1, 1, 0, 0});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->updated, 2);
  EXPECT_EQ(r->stale, 2);
  // Keys keep naming rows after the ring wrapped.
  for (int draw = 0; draw < 20; ++draw) {
    ASSERT_TRUE(table->Sample(10, Soon(), batch.ptrs, nullptr, &keys).ok());
    for (int k = 0; k < 10; ++k) {
      ASSERT_EQ(static_cast<float>(keys.keys[k]), batch.RowValue(k));
      ASSERT_NE(keys.keys[k], 4u);   // Priority 0.
      ASSERT_NE(keys.keys[k], 12u);  // Priority 0.
      ASSERT_GE(keys.keys[k], 4u);   // Evicted rows are gone.
    }
  }
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.sampler(), "prioritized (exponent 1)");
}

TEST(PrioritizedTableTest, BadPrioritiesNameTheEntryAndChangeNothing) {
  auto table = *Table::Create(PrioritizedTable(10, 1.0));
  PutRows(*table, 0, 4, 0);
  EXPECT_THAT(table->UpdatePriorities({0, 1}, {0.0, -1.0}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("priorities[1]")));
  EXPECT_THAT(table->UpdatePriorities({0, 1}, {0.0, INFINITY}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("priorities[1]")));
  EXPECT_THAT(table->UpdatePriorities({0, 1}, {0.0, std::nan("")}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("priorities[1]")));
  EXPECT_THAT(table->UpdatePriorities({0}, {}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("0 values for 1 keys")));
  // Row 0 keeps its priority: the rejected requests set nothing.
  Batch batch(table->columns(), 4);
  SampledKeys keys;
  ASSERT_TRUE(table->Sample(4, Soon(), batch.ptrs, nullptr, &keys).ok());
  EXPECT_DOUBLE_EQ(keys.probabilities[0], 0.25);
}

TEST(PrioritizedTableTest, UniformTablesRefusePriorities) {
  auto table = *Table::Create(SmallTable(10));
  PutRows(*table, 0, 4, 0);
  EXPECT_THAT(table->UpdatePriorities({0}, {1}).status(),
              StatusIs(absl::StatusCode::kFailedPrecondition));
  Batch batch(table->columns(), 4);
  SampledKeys keys;
  ASSERT_TRUE(table->Sample(4, Soon(), batch.ptrs, nullptr, &keys).ok());
  EXPECT_TRUE(keys.keys.empty());
}

// A sampler the table knows nothing about, installed through TableOptions: always the
// newest row.
class NewestSampler final : public Sampler {
 public:
  void OnInsert(int64_t, int64_t) override {}
  void Sample(int64_t oldest, int64_t size, int64_t capacity, int64_t n, Rng&,
              int64_t* slots) override {
    for (int64_t k = 0; k < n; ++k) slots[k] = (oldest + size - 1) % capacity;
  }
  void Clear() override {}
  std::string Describe() const override { return "newest"; }
};

TEST(SamplerInterfaceTest, ACustomSamplerIsInstalledWithoutTouchingTheTable) {
  TableOptions o = SmallTable(8);
  o.make_sampler = [](int64_t) -> std::unique_ptr<Sampler> {
    return std::make_unique<NewestSampler>();
  };
  auto table = *Table::Create(o);
  PutRows(*table, 0, 5, 0);
  PutRows(*table, 1, 6, 5);  // Wraps: the newest row, 10, sits in slot 2.
  Batch batch(table->columns(), 8);
  ASSERT_TRUE(table->Sample(8, Soon(), batch.ptrs).ok());
  for (int k = 0; k < 8; ++k) EXPECT_EQ(batch.RowValue(k), 10.0f);
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.sampler(), "newest");
}

TEST(SamplerInterfaceTest, UniformSamplingStaysUniformAfterTheRingWraps) {
  constexpr int kRows = 100;
  constexpr int kDraws = 200'000;
  auto table = *Table::Create(SmallTable(kRows));
  PutRows(*table, 0, 70, 0);
  PutRows(*table, 1, 70, 70);
  PutRows(*table, 2, 70, 140);  // Live rows 110..209, the oldest at slot 10.
  std::vector<int> counts(kRows, 0);
  Batch batch(table->columns(), kRows);
  for (int b = 0; b < kDraws / kRows; ++b) {
    ASSERT_TRUE(table->Sample(kRows, Soon(), batch.ptrs).ok());
    for (int k = 0; k < kRows; ++k) {
      const int row = static_cast<int>(batch.RowValue(k));
      ASSERT_GE(row, 110);
      ASSERT_LT(row, 210);
      ++counts[row - 110];
    }
  }
  const double expected = static_cast<double>(kDraws) / kRows;
  double chi2 = 0;
  for (int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 148.2);  // 99 degrees of freedom, P = 0.001.
}

TEST(SamplerConfigTest, TheConfigSelectsAndValidatesTheSampler) {
  absl::StatusOr<v1::ExperimentConfig> c =
      ParseExperimentConfig("", {"replay.sampler=SAMPLER_PRIORITIZED"});
  ASSERT_TRUE(c.ok()) << c.status();
  absl::StatusOr<TableOptions> o = TableOptionsFromConfig(*c);
  ASSERT_TRUE(o.ok()) << o.status();
  auto table = *Table::Create(*o);
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.sampler(), "prioritized (exponent 0.6)");
  EXPECT_THAT(ParseExperimentConfig(
                  "", {"replay.sampler=SAMPLER_PRIORITIZED", "replay.priority_exponent=0"})
                  .status(),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("replay.priority_exponent: must be in (0, 1]")));
  EXPECT_THAT(ParseExperimentConfig("", {"replay.sampler=SAMPLER_FANCY"}).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("replay.sampler")));
  // An unknown number passes the text parser (proto3 enums are open): the loader refuses it.
  EXPECT_THAT(
      ParseExperimentConfig("", {"replay.sampler=7"}).status(),
      StatusIs(absl::StatusCode::kInvalidArgument,
               HasSubstr("replay.sampler: must be SAMPLER_UNIFORM or SAMPLER_PRIORITIZED")));
  // A config built in code, bypassing the loader: TableOptionsFromConfig checks again.
  v1::ExperimentConfig raw = *ParseExperimentConfig("", {});
  raw.mutable_replay()->set_sampler(v1::SAMPLER_PRIORITIZED);
  raw.mutable_replay()->set_priority_exponent(0);
  EXPECT_THAT(TableOptionsFromConfig(raw).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("replay.priority_exponent")));
  raw.mutable_replay()->set_sampler(static_cast<v1::ReplaySampler>(7));
  EXPECT_THAT(TableOptionsFromConfig(raw).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("replay.sampler")));
}

}  // namespace
}  // namespace rmarl::replay
