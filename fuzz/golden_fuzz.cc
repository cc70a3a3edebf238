// Harness: a reference-trajectory JSON file (envs/golden.h) through ParseGoldenEpisode and
// then the parity check, which loads its state into the engine and replays its actions.
// Properties: nothing crashes (JSON of any shape, any numbers, NaN actions, wrong sizes);
// a parity report covers exactly the file's steps.
#include <cstdint>
#include <filesystem>
#include <string>

#include "envs/golden.h"
#include "envs/parity.h"
#include "fuzz/fuzz_util.h"
#include "nlohmann/json.hpp"

namespace rmarl::fuzz {
namespace {

// The shipped files, cut to their first steps so that the fuzzer's inputs stay small.
Seeds MakeSeeds() {
  Seeds seeds;
  for (const auto& f : SourceFiles("tests/data/mpe_golden", ".json")) {
    nlohmann::json j = nlohmann::json::parse(ReadFileOrDie(f.string()));
    if (j.contains("steps") && j["steps"].is_array() && j["steps"].size() > 2) {
      j["steps"].erase(j["steps"].begin() + 2, j["steps"].end());
    }
    seeds.emplace_back(f.stem().string(), j.dump());
  }
  return seeds;
}

int TestOne(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<envs::GoldenEpisode> episode = envs::ParseGoldenEpisode(text);
  if (!episode.ok()) {
    FUZZ_CHECK(!episode.status().message().empty());
    return 0;
  }
  absl::StatusOr<envs::ParityReport> report = envs::CheckParity(*episode);
  if (report.ok()) {
    FUZZ_CHECK(report->steps == static_cast<int>(episode->steps.size()));
    (void)envs::FormatReport(*report);
  }
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
