#include "obs/event_file.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "gtest/gtest.h"
#include "obs/crc32c.h"
#include "obs/metrics_log.h"
#include "rmarl/v1/tfevent.pb.h"

namespace rmarl::obs {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Check values published with the polynomial (RFC 3720, appendix B.4; the "123456789" check).
TEST(Crc32c, MatchesPublishedCheckValues) {
  EXPECT_EQ(Crc32c("123456789"), 0xE3069283u);
  EXPECT_EQ(Crc32c(std::string(32, '\0')), 0x8A9136AAu);
  EXPECT_EQ(Crc32c(std::string(32, '\xff')), 0x62A8AB43u);
  std::string ascending;
  for (int i = 0; i < 32; ++i) ascending.push_back(static_cast<char>(i));
  EXPECT_EQ(Crc32c(ascending), 0x46DD794Eu);
  EXPECT_EQ(Crc32c(""), 0u);
}

TEST(Crc32c, ContinuesAcrossPiecesAndMaskRoundTrips) {
  const std::string s = "the quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32c(s.substr(7), Crc32c(s.substr(0, 7))), Crc32c(s));
  for (uint32_t c : {0u, 1u, 0xE3069283u, 0xFFFFFFFFu}) EXPECT_EQ(UnmaskCrc(MaskCrc(c)), c);
  EXPECT_NE(MaskCrc(0x12345678u), 0x12345678u);
}

TEST(FrameRecord, LaysOutLengthCrcDataCrc) {
  const std::string f = FrameRecord("abc");
  ASSERT_EQ(f.size(), 3u + 16u);
  EXPECT_EQ(f.substr(0, 8), std::string("\x03\0\0\0\0\0\0\0", 8));
  EXPECT_EQ(f.substr(12, 3), "abc");
  auto le32 = [&](size_t off) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t{static_cast<unsigned char>(f[off + i])} << (8 * i);
    return v;
  };
  EXPECT_EQ(le32(8), MaskCrc(Crc32c(f.substr(0, 8))));
  EXPECT_EQ(le32(15), MaskCrc(Crc32c("abc")));
}

TEST(ParseRecords, RoundTripsAndNamesTheCorruptRecord) {
  const std::string two = FrameRecord("first") + FrameRecord(std::string(1000, 'x'));
  auto r = ParseRecords(two);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0], "first");
  EXPECT_EQ((*r)[1], std::string(1000, 'x'));

  std::string bad_data = two;
  bad_data[two.size() - 10] ^= 1;  // Inside the second record's data.
  EXPECT_EQ(ParseRecords(bad_data).status().message(), "record 1 at byte 21: data CRC mismatch");
  std::string bad_len = two;
  bad_len[21] ^= 1;  // The second record's length.
  EXPECT_EQ(ParseRecords(bad_len).status().message(), "record 1 at byte 21: length CRC mismatch");
  EXPECT_NE(ParseRecords(two.substr(0, two.size() - 1)).status().message().find("truncated data"),
            std::string::npos);
}

TEST(EventFileWriter, WritesVersionThenScalarEvents) {
  const std::string dir = ::testing::TempDir() + "/event_file_test";
  std::filesystem::remove_all(dir);
  auto w = EventFileWriter::Create(dir);
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_EQ(std::filesystem::path((*w)->path()).parent_path(), dir);
  EXPECT_EQ(std::filesystem::path((*w)->path()).filename().string().rfind("events.out.tfevents.", 0),
            0u);
  ASSERT_TRUE((*w)->WriteScalars(250, 1.5e9, {{"a/return", -7.25}, {"b", 3.0}}).ok());
  ASSERT_TRUE((*w)->WriteScalars(500, 1.5e9 + 1, {{"a/return", 0.125}}).ok());
  // Flushed per event: readable before the writer closes.
  auto records = ParseRecords(ReadAll((*w)->path()));
  ASSERT_TRUE(records.ok()) << records.status();
  ASSERT_EQ(records->size(), 3u);
  v1::TfEvent e;
  ASSERT_TRUE(e.ParseFromString((*records)[0]));
  EXPECT_EQ(e.file_version(), "brain.Event:2");
  ASSERT_TRUE(e.ParseFromString((*records)[1]));
  EXPECT_EQ(e.step(), 250);
  EXPECT_EQ(e.wall_time(), 1.5e9);
  ASSERT_EQ(e.summary().value_size(), 2);
  EXPECT_EQ(e.summary().value(0).tag(), "a/return");
  EXPECT_EQ(e.summary().value(0).simple_value(), -7.25f);
  EXPECT_EQ(e.summary().value(1).simple_value(), 3.0f);
  ASSERT_TRUE(e.ParseFromString((*records)[2]));
  EXPECT_EQ(e.step(), 500);
  EXPECT_EQ(e.summary().value(0).simple_value(), 0.125f);
}

TEST(EventFileWriter, UnwritableDirectoryIsAnErrorNamingIt) {
  auto w = EventFileWriter::Create("/proc/no_such_dir_for_events");
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.status().message().find("/proc/no_such_dir_for_events"), std::string::npos);
}

TEST(MetricsLog, WritesCsvJsonlAndEventsAndContinuesOnAppend) {
  const std::string dir = ::testing::TempDir() + "/metrics_log_test";
  std::filesystem::remove_all(dir);
  const std::vector<MetricColumn> cols = {{"env_steps", -1}, {"ret", 2}};
  {
    auto log = MetricsLog::Open(dir, cols);
    ASSERT_TRUE(log.ok()) << log.status();
    ASSERT_TRUE((*log)->Append(100, {100, -1.234}).ok());
    EXPECT_EQ((*log)->Append(200, {1}).message(), "metrics row has 1 values for 2 columns");
  }
  {
    auto log = MetricsLog::Open(dir, cols, /*append=*/true);  // Same header: continued.
    ASSERT_TRUE(log.ok()) << log.status();
    ASSERT_TRUE((*log)->Append(200, {200, std::nan("")}).ok());
  }
  EXPECT_EQ(ReadAll(dir + "/metrics.csv"), "env_steps,ret\n100,-1.23\n200,nan\n");
  EXPECT_EQ(ReadAll(dir + "/metrics.jsonl"),
            "{\"env_steps\":100,\"ret\":-1.23}\n{\"env_steps\":200,\"ret\":null}\n");
  {
    auto log = MetricsLog::Open(dir, {{"other", 1}}, /*append=*/true);  // New columns: afresh,
    ASSERT_TRUE(log.ok()) << log.status();
  }
  EXPECT_EQ(ReadAll(dir + "/metrics.csv"), "other\n");  // the old curve kept aside.
  EXPECT_EQ(ReadAll(dir + "/metrics.prev1.csv"), "env_steps,ret\n100,-1.23\n200,nan\n");
  EXPECT_EQ(ReadAll(dir + "/metrics.prev1.jsonl"),
            "{\"env_steps\":100,\"ret\":-1.23}\n{\"env_steps\":200,\"ret\":null}\n");
  {
    auto log = MetricsLog::Open(dir, cols, /*append=*/true);  // Changed again: prev2.
    ASSERT_TRUE(log.ok()) << log.status();
  }
  EXPECT_EQ(ReadAll(dir + "/metrics.prev2.csv"), "other\n");
  int event_files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    event_files += e.path().filename().string().rfind("events.out.tfevents.", 0) == 0;
  EXPECT_EQ(event_files, 4);  // One per Open, never overwritten, even within one second.
}

}  // namespace
}  // namespace rmarl::obs
