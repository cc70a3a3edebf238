#include "replay/table.h"

#include <cmath>
#include <set>
#include <thread>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/replay/test_util.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::replay {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

absl::StatusOr<InsertResult> Put(Table& table, uint64_t actor, uint64_t seq, int64_t rows,
                                 float value0, bool accept_gap = false, uint64_t incarnation = 1) {
  const v1::TransitionChunk chunk =
      MakeChunk(table.options().schema, actor, seq, rows, value0, incarnation);
  return table.Insert({actor, incarnation, seq}, accept_gap, View(chunk), Soon());
}

TEST(TableTest, EvictsTheOldestRowsFirst) {
  auto table = *Table::Create(SmallTable(/*capacity=*/10));
  ASSERT_TRUE(Put(*table, 1, 0, 4, 0.0f).ok());
  ASSERT_TRUE(Put(*table, 1, 1, 4, 100.0f).ok());
  ASSERT_TRUE(Put(*table, 1, 2, 4, 200.0f).ok());
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.size(), 10);
  EXPECT_EQ(info.evictions(), 2u);
  EXPECT_EQ(info.total_inserts(), 12u);
  const std::set<float> live = {2, 3, 100, 101, 102, 103, 200, 201, 202, 203};
  std::set<float> seen;
  Batch batch(table->columns(), 10);
  for (int b = 0; b < 50; ++b) {
    ASSERT_TRUE(table->Sample(10, Soon(), batch.ptrs).ok());
    for (int k = 0; k < 10; ++k) seen.insert(batch.RowValue(k));
  }
  EXPECT_EQ(seen, live);
}

TEST(TableTest, SamplesUniformlyWithReplacement) {
  constexpr int kRows = 100;
  constexpr int kDraws = 200'000;
  auto table = *Table::Create(SmallTable(kRows));
  ASSERT_TRUE(Put(*table, 1, 0, kRows / 2, 0.0f).ok());
  ASSERT_TRUE(Put(*table, 1, 1, kRows / 2, kRows / 2).ok());
  std::vector<int> counts(kRows, 0);
  Batch batch(table->columns(), kRows);
  for (int b = 0; b < kDraws / kRows; ++b) {
    ASSERT_TRUE(table->Sample(kRows, Soon(), batch.ptrs).ok());
    for (int k = 0; k < kRows; ++k) ++counts[static_cast<int>(batch.RowValue(k))];
  }
  const double expected = static_cast<double>(kDraws) / kRows;
  double chi2 = 0;
  for (int c : counts) chi2 += (c - expected) * (c - expected) / expected;
  // 99 degrees of freedom: P(chi2 > 148.2) = 0.001.
  EXPECT_LT(chi2, 148.2);
  EXPECT_GT(chi2, 60.0);  // A suspiciously perfect fit would mean the draws are not random.
}

TEST(TableTest, DuplicatesAreDroppedAndGapsRejected) {
  auto table = *Table::Create(SmallTable(100));
  ASSERT_TRUE(Put(*table, 7, 0, 5, 0.0f).ok());
  absl::StatusOr<InsertResult> dup = Put(*table, 7, 0, 5, 50.0f);
  ASSERT_TRUE(dup.ok());
  EXPECT_TRUE(dup->duplicate);
  EXPECT_EQ(dup->next_expected_sequence, 1u);
  EXPECT_THAT(Put(*table, 7, 3, 5, 0.0f),
              StatusIs(absl::StatusCode::kOutOfRange,
                       AllOf(HasSubstr("sequence"), HasSubstr("expected 1"))));
  EXPECT_EQ(table->size(), 5);
  ASSERT_TRUE(Put(*table, 7, 3, 5, 0.0f, /*accept_gap=*/true).ok());
  EXPECT_EQ(table->size(), 10);
  // A new incarnation of the same actor starts its own numbering.
  ASSERT_TRUE(Put(*table, 7, 0, 5, 0.0f, false, /*incarnation=*/2).ok());
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.size(), 15);
  EXPECT_EQ(info.duplicate_chunks(), 1u);
  EXPECT_EQ(info.rejected_chunks(), 1u);
  ASSERT_EQ(info.actors_size(), 1);
  EXPECT_EQ(info.actors(0).incarnation(), 2u);
  EXPECT_EQ(info.actors(0).last_sequence(), 0u);
}

TEST(TableTest, AFullSequenceTableExpiresIdleActorsOnly) {
  absl::Time now = absl::FromUnixSeconds(1'000'000);
  TableOptions options = SmallTable(100);
  options.max_actors = 2;
  options.actor_expiry = absl::Minutes(10);
  options.clock = [&now] { return now; };
  auto table = *Table::Create(options);
  ASSERT_TRUE(Put(*table, 1, 0, 1, 0.0f).ok());
  now += absl::Minutes(6);
  ASSERT_TRUE(Put(*table, 2, 0, 1, 0.0f).ok());
  // Both wrote within the expiry: a third actor is refused, naming both limits.
  EXPECT_THAT(Put(*table, 3, 0, 1, 0.0f),
              StatusIs(absl::StatusCode::kResourceExhausted,
                       AllOf(HasSubstr("limits.max_replay_actors"),
                             HasSubstr("limits.replay_actor_expiry_s"))));
  now += absl::Minutes(5);  // Actor 1 idle 11 min, actor 2 idle 5 min.
  ASSERT_TRUE(Put(*table, 3, 0, 1, 0.0f).ok());
  v1::ReplayInfo info;
  table->FillInfo(&info);
  EXPECT_EQ(info.expired_actors(), 1u);
  ASSERT_EQ(info.actors_size(), 2);
  EXPECT_EQ(info.actors(0).actor_id(), 2u);
  EXPECT_EQ(info.actors(1).actor_id(), 3u);
  // Actor 2 keeps its sequence: its next chunk continues, a repeat is a duplicate.
  absl::StatusOr<InsertResult> again = Put(*table, 2, 0, 1, 0.0f);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->duplicate);
  // An actor already known never triggers a sweep, however long others idle.
  now += absl::Hours(2);
  ASSERT_TRUE(Put(*table, 2, 1, 1, 0.0f).ok());
  table->FillInfo(&info);
  EXPECT_EQ(info.expired_actors(), 1u);
}

TEST(TableTest, RejectsBadSampleSizesAndOversizedChunks) {
  auto table = *Table::Create(SmallTable(10));
  Batch batch(table->columns(), 11);
  EXPECT_THAT(table->Sample(0, Soon(), batch.ptrs),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("batch_size")));
  EXPECT_THAT(table->Sample(11, Soon(), batch.ptrs),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("capacity = 10")));
  const v1::TransitionChunk big = MakeChunk(table->options().schema, 1, 0, 11, 0.0f);
  EXPECT_THAT(table->Insert({1, 1, 0}, false, View(big), Soon()),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("1 to 10 transitions")));
}

TEST(TableTest, NoTornRowsWhileInsertsRun) {
  auto table = *Table::Create(SmallTable(/*capacity=*/256));
  ASSERT_TRUE(Put(*table, 1, 0, 256, 0.0f).ok());
  std::thread writer([&] {
    for (uint64_t seq = 1; seq <= 3000; ++seq) {
      ASSERT_TRUE(Put(*table, 1, seq, 16, static_cast<float>(seq * 16)).ok());
    }
  });
  Batch batch(table->columns(), 64);
  int torn = 0;
  for (int b = 0; b < 3000; ++b) {
    ASSERT_TRUE(table->Sample(64, Soon(), batch.ptrs).ok());
    for (int k = 0; k < 64; ++k) torn += std::isnan(batch.RowValue(k));
  }
  writer.join();
  EXPECT_EQ(torn, 0);
}

TEST(TableTest, OptionsValidateNamesTheField) {
  TableOptions o = SmallTable(10);
  o.capacity = -5;
  EXPECT_THAT(Table::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("replay.capacity")));
  o = SmallTable(10);
  o.max_chunk_transitions = 11;
  EXPECT_THAT(Table::Create(o),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("max_chunk_transitions")));
}

}  // namespace
}  // namespace rmarl::replay
