// Replays every reference trajectory in tests/data/mpe_golden through the engine.
#include "envs/golden.h"

#include <filesystem>
#include <string>
#include <vector>

#include "envs/parity.h"
#include "gtest/gtest.h"

namespace rmarl::envs {
namespace {

std::vector<std::string> GoldenFiles() {
  std::vector<std::string> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(RMARL_TEST_DATA_DIR) + "/mpe_golden")) {
    if (entry.path().extension() == ".json") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(GoldenTest, ShipsSixteenReferenceEpisodesCoveringEveryScenario) {
  const std::vector<std::string> files = GoldenFiles();
  EXPECT_EQ(files.size(), 16u);
  for (const std::string& name : RegisteredScenarios()) {
    int count = 0;
    for (const std::string& f : files) count += f.find("/" + name + "_") != std::string::npos;
    EXPECT_EQ(count, 4) << name;
  }
}

class GoldenReplayTest : public testing::TestWithParam<std::string> {};

TEST_P(GoldenReplayTest, MatchesReferenceWithinOneNanoAndBitForBit) {
  absl::StatusOr<GoldenEpisode> ep = LoadGoldenEpisode(GetParam());
  ASSERT_TRUE(ep.ok()) << ep.status();
  absl::StatusOr<ParityReport> report = CheckParity(*ep, /*tolerance=*/1e-9);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_TRUE(report->passed) << FormatReport(*report);
  EXPECT_EQ(report->steps, 25);
  for (const QuantityDeviation& q : report->quantities) {
    EXPECT_GT(q.values, 0) << q.quantity;
    // With glibc exp and the overrides applied, the engine is exact, not just close.
    EXPECT_EQ(q.not_identical, 0) << q.quantity << " worst at " << q.worst_at << "\n"
                                  << FormatReport(*report);
  }
}

INSTANTIATE_TEST_SUITE_P(AllFiles, GoldenReplayTest, testing::ValuesIn(GoldenFiles()),
                         [](const testing::TestParamInfo<std::string>& param) {
                           return std::filesystem::path(param.param).stem().string();
                         });

}  // namespace
}  // namespace rmarl::envs
