#include "replay/checkpoint.h"

#include <filesystem>
#include <fstream>
#include <limits>
#include <cstring>
#include <thread>

#include "absl/synchronization/notification.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/replay/test_util.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::replay {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "rmarl_ckpt_" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

// Capacity 50 filled past wrap-around by two actors, with samples drawn.
std::unique_ptr<Table> FilledTable() {
  auto table = *Table::Create(SmallTable(50));
  const v1::Schema& schema = table->options().schema;
  float value = 0;
  for (uint64_t seq = 0; seq < 13; ++seq) {
    for (uint64_t actor : {3u, 9u}) {
      const int64_t rows = 1 + static_cast<int64_t>((seq + actor) % 7);
      const v1::TransitionChunk c = MakeChunk(schema, actor, seq, rows, value);
      value += rows;
      EXPECT_TRUE(table->Insert({actor, 1, seq}, false, View(c), Soon()).ok());
    }
  }
  Batch batch(table->columns(), 20);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(table->Sample(20, Soon(), batch.ptrs).ok());
  return table;
}

// Every live row of a table, oldest first, as bytes per column.
std::vector<std::vector<char>> Rows(const Table& t) {
  const TableSnapshot s = t.Snapshot();
  const int64_t n = static_cast<int64_t>(s.end_row - s.first_row);
  std::vector<std::vector<char>> cols;
  std::vector<char*> dest;
  for (const ColumnSpec& c : t.columns()) {
    cols.emplace_back(n * c.width * sizeof(float));
    dest.push_back(cols.back().data());
  }
  EXPECT_EQ(t.CopyRows(s.first_row, s.end_row, n, dest).second, n);
  return cols;
}

v1::ReplayInfo InfoWithoutTimers(const Table& t) {
  v1::ReplayInfo info;
  t.FillInfo(&info);
  info.mutable_rate_limiter()->clear_insert_blocked_ns();
  info.mutable_rate_limiter()->clear_sample_blocked_ns();
  return info;
}

TEST(CheckpointTest, RoundTripRestoresRowsCountersLimiterAndSequences) {
  const std::string dir = TempDir("roundtrip");
  auto table = FilledTable();
  absl::StatusOr<v1::CheckpointInfo> info = WriteCheckpoint(*table, dir, /*rows_per_block=*/7);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->transitions(), 50);
  EXPECT_FALSE(std::filesystem::exists(dir + "/replay.ckpt.tmp"));
  auto restored = *Table::Create(SmallTable(50));
  ASSERT_TRUE(RestoreCheckpoint(info->path(), restored.get()).ok());
  EXPECT_EQ(InfoWithoutTimers(*restored).DebugString(), InfoWithoutTimers(*table).DebugString());
  EXPECT_EQ(Rows(*restored), Rows(*table));
  // The restored sequence table still drops duplicates and the limiter goes on counting.
  const v1::TransitionChunk again = MakeChunk(restored->options().schema, 3, 12, 2, 0.0f);
  EXPECT_TRUE((*restored->Insert({3, 1, 12}, false, View(again), Soon())).duplicate);
}

TEST(CheckpointTest, EmptyTableRoundTrips) {
  const std::string dir = TempDir("empty");
  auto table = *Table::Create(SmallTable(10));
  ASSERT_TRUE(WriteCheckpoint(*table, dir).ok());
  auto restored = *Table::Create(SmallTable(10));
  const absl::Status s = RestoreCheckpoint(dir + "/replay.ckpt", restored.get());
  ASSERT_TRUE(s.ok()) << s;
  EXPECT_EQ(restored->size(), 0);
}

void FlipByte(const std::string& path, int64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(offset);
  char c;
  f.get(c);
  f.seekp(offset);
  f.put(static_cast<char>(c ^ 0x20));
}

TEST(CheckpointTest, CorruptOrTruncatedFilesAreDataLossNeverSilentlyUsed) {
  const std::string dir = TempDir("corrupt");
  auto table = FilledTable();
  const std::string path = WriteCheckpoint(*table, dir)->path();
  const int64_t size = static_cast<int64_t>(std::filesystem::file_size(path));
  std::filesystem::copy_file(path, path + ".orig");

  FlipByte(path, size / 2);  // Inside the rows.
  auto t1 = *Table::Create(SmallTable(50));
  EXPECT_THAT(RestoreCheckpoint(path, t1.get()),
              StatusIs(absl::StatusCode::kDataLoss, HasSubstr("CRC-32")));

  std::filesystem::copy_file(path + ".orig", path,
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(path, size - 100);
  auto t2 = *Table::Create(SmallTable(50));
  EXPECT_THAT(RestoreCheckpoint(path, t2.get()),
              StatusIs(absl::StatusCode::kDataLoss, HasSubstr("truncated")));

  std::filesystem::copy_file(path + ".orig", path,
                             std::filesystem::copy_options::overwrite_existing);
  FlipByte(path, 0);  // The magic.
  auto t3 = *Table::Create(SmallTable(50));
  EXPECT_THAT(RestoreCheckpoint(path, t3.get()),
              StatusIs(absl::StatusCode::kDataLoss, HasSubstr("magic")));

  // Found by fuzz/replay_checkpoint_fuzz: a block row count of 2^63 or more passed the
  // bounds as a negative number, and the buffer for it threw (the server aborted).
  std::filesystem::copy_file(path + ".orig", path,
                             std::filesystem::copy_options::overwrite_existing);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    uint64_t header_len = 0;
    f.seekg(8);
    f.read(reinterpret_cast<char*>(&header_len), 8);
    const uint64_t huge = (uint64_t{1} << 63) | 5;
    f.seekp(static_cast<std::streamoff>(16 + header_len));  // The first block's row count.
    f.write(reinterpret_cast<const char*>(&huge), 8);
  }
  auto t5 = *Table::Create(SmallTable(50));
  EXPECT_THAT(RestoreCheckpoint(path, t5.get()),
              StatusIs(absl::StatusCode::kDataLoss, HasSubstr("block 0 header is corrupt")));

  std::ofstream(path, std::ios::trunc) << "not a checkpoint";
  auto t4 = *Table::Create(SmallTable(50));
  EXPECT_THAT(RestoreCheckpoint(path, t4.get()), StatusIs(absl::StatusCode::kDataLoss));
  EXPECT_THAT(RestoreCheckpoint(dir + "/missing", t4.get()), StatusIs(absl::StatusCode::kNotFound));
}

TEST(CheckpointTest, RowsInsertWouldRefuseAreDataLossEvenWithAValidCrc) {
  // Found by fuzz/replay_checkpoint_fuzz: the CRC proves a file intact, not its rows valid.
  // The table itself takes any view (the service validates), so a table holding such rows
  // writes a checkpoint whose CRC matches.
  for (const auto& [column_from_end, value] :
       {std::pair{3, std::numeric_limits<float>::quiet_NaN()}, std::pair{2, 0.5f}}) {
    auto table = *Table::Create(SmallTable(50));
    v1::TransitionChunk c = MakeChunk(table->options().schema, 1, 0, 4, 0.0f);
    std::string* data = c.mutable_columns()->mutable_done()->mutable_data();
    if (column_from_end == 3) {  // The last agent's next_obs.
      data = c.mutable_columns()->mutable_agents(2)->mutable_next_obs()->mutable_data();
    }
    std::memcpy(data->data() + 2 * sizeof(float), &value, sizeof(float));
    ColumnsView view;  // Unchecked, as ViewColumns would refuse the NaN.
    view.rows = 4;
    for (const v1::Tensor* t : TensorsOf(c.columns())) view.columns.push_back(t->data().data());
    ASSERT_TRUE(table->Insert({1, 1, 0}, false, view, Soon()).ok());
    const std::string dir = TempDir("invalid_rows");
    ASSERT_TRUE(WriteCheckpoint(*table, dir).ok());
    auto fresh = *Table::Create(SmallTable(50));
    EXPECT_THAT(RestoreCheckpoint(dir + "/replay.ckpt", fresh.get()),
                StatusIs(absl::StatusCode::kDataLoss,
                         AllOf(HasSubstr(column_from_end == 3 ? "not finite" : "must be 0 or 1"),
                               HasSubstr("row "))));
  }
}

TEST(CheckpointTest, MismatchedSchemaOrCapacityIsAClearError) {
  const std::string dir = TempDir("mismatch");
  auto table = FilledTable();
  const std::string path = WriteCheckpoint(*table, dir)->path();
  auto bigger = *Table::Create(SmallTable(60));
  EXPECT_THAT(RestoreCheckpoint(path, bigger.get()),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("checkpoint.capacity 50")));
  TableOptions tag = SmallTable(50);
  tag.schema = SchemaFor("simple_tag");
  auto other = *Table::Create(tag);
  EXPECT_THAT(
      RestoreCheckpoint(path, other.get()),
      StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("checkpoint.schema.scenario")));
}

TEST(CheckpointTest, RowsEvictedDuringTheWriteLeaveAGapAndEveryRowWrittenIsRestored) {
  const std::string dir = TempDir("gap");
  auto table = FilledTable();
  const std::vector<std::vector<char>> before = Rows(*table);  // 50 rows, oldest first.
  const v1::TransitionChunk late = MakeChunk(table->options().schema, 2, 0, 20, 1000.0f);
  std::vector<int64_t> progress;
  // After the first block of 7 rows, 20 new rows evict the 20 oldest: 13 of them not yet written.
  absl::StatusOr<v1::CheckpointInfo> info =
      WriteCheckpoint(*table, dir, /*rows_per_block=*/7, [&](int64_t written, int64_t total) {
        EXPECT_EQ(total, 50);
        if (progress.empty()) {
          EXPECT_TRUE(table->Insert({2, 1, 0}, false, View(late), Soon()).ok());
        }
        progress.push_back(written);
      });
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->transitions(), 7 + 30);
  EXPECT_EQ(progress, (std::vector<int64_t>{7, 14, 21, 28, 35, 37}));
  auto restored = *Table::Create(SmallTable(50));
  ASSERT_TRUE(RestoreCheckpoint(info->path(), restored.get()).ok());
  ASSERT_EQ(restored->size(), 37);
  const std::vector<std::vector<char>> after = Rows(*restored);
  for (size_t c = 0; c < before.size(); ++c) {
    const size_t row = table->columns()[c].width * sizeof(float);
    std::vector<char> expected(before[c].begin(), before[c].begin() + 7 * row);
    expected.insert(expected.end(), before[c].begin() + 20 * row, before[c].end());
    EXPECT_EQ(after[c], expected) << table->columns()[c].name;
  }
  // The counters are the snapshot's: the late chunk is not in this checkpoint.
  v1::ReplayInfo live, back;
  table->FillInfo(&live);
  restored->FillInfo(&back);
  EXPECT_EQ(back.total_inserts(), live.total_inserts() - 20);
  EXPECT_EQ(back.actors_size(), live.actors_size() - 1);
}

TEST(CheckpointTest, InsertsAndSamplesFlowWhileACheckpointIsWritten) {
  const std::string dir = TempDir("concurrent");
  constexpr int64_t kCapacity = 200'000;  // About 100 MB of simple_spread transitions.
  auto table = *Table::Create(SmallTable(kCapacity));
  const v1::Schema& schema = table->options().schema;
  const v1::TransitionChunk chunk = MakeChunk(schema, 1, 0, 4096, 0.0f);
  uint64_t seq = 0;
  for (; seq * 4096 < kCapacity; ++seq) {
    ASSERT_TRUE(table->Insert({1, 1, seq}, false, View(chunk), Soon()).ok());
  }
  absl::Notification done, mid_insert_done;
  absl::StatusOr<v1::CheckpointInfo> info;
  bool mid_insert_ok = false, mid_insert_in_time = false;
  std::thread mid_inserter;
  const v1::TransitionChunk mid = MakeChunk(schema, 3, 0, 64, 0.0f);
  std::thread writer([&] {
    // Between two blocks, another thread's insert must complete while the write is still
    // going: the table is never locked across blocks. (Checked by events, not by a duration.)
    info = WriteCheckpoint(*table, dir, 4096, [&](int64_t written, int64_t) {
      if (written != 4096) return;
      mid_inserter = std::thread([&] {
        mid_insert_ok = table->Insert({3, 1, 0}, false, View(mid), Soon()).ok();
        mid_insert_done.Notify();
      });
      mid_insert_in_time = mid_insert_done.WaitForNotificationWithTimeout(absl::Seconds(60));
    });
    done.Notify();
  });
  const v1::TransitionChunk small = MakeChunk(schema, 2, 0, 64, 0.0f);
  Batch batch(table->columns(), 1024);
  int inserts_during = 0, samples_during = 0;
  for (uint64_t s = 0; s < 100'000 && !done.HasBeenNotified(); ++s) {
    ASSERT_TRUE(table->Insert({2, 1, s}, false, View(small), Soon()).ok());
    ++inserts_during;
    if (s % 8 == 0 && table->Sample(1024, Soon(), batch.ptrs).ok()) ++samples_during;
  }
  writer.join();
  if (mid_inserter.joinable()) mid_inserter.join();
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_GT(inserts_during, 0);
  EXPECT_GT(samples_during, 0);
  EXPECT_TRUE(mid_insert_in_time) << "an insert waited for the checkpoint's end";
  EXPECT_TRUE(mid_insert_ok);
  // The lock-hold figure is the benchmark's business (replay_bench); here it must be reported.
  EXPECT_GT(info->max_lock_hold_us(), 0);
  // The checkpoint holds the snapshot's rows (those evicted meanwhile excepted).
  EXPECT_GT(info->transitions(), kCapacity - 64 * inserts_during - 1);
  auto restored = *Table::Create(SmallTable(kCapacity));
  ASSERT_TRUE(RestoreCheckpoint(info->path(), restored.get()).ok());
  EXPECT_EQ(restored->size(), info->transitions());
}

}  // namespace
}  // namespace rmarl::replay
