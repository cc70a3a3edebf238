// Harness: the experiment config loader, protobuf text plus --set overrides (the input is
// the text, then NUL-separated overrides). Properties: nothing crashes; an accepted config
// has a schema and a rate limiter, and its text (ConfigToText, what a run directory keeps)
// reads back, complete, to the same text.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_split.h"
#include "config/config.h"
#include "fuzz/fuzz_util.h"

namespace rmarl::fuzz {
namespace {

Seeds MakeSeeds() {
  Seeds seeds;
  const std::vector<std::string> overrides = {
      std::string("\0replay.capacity=5000\0env.scenario=simple_tag", 45),
      std::string("\0algorithm.agents=MADDPG\0env.reward_uncertainty.lambda=2", 56),
      std::string("\0limits.max_sample_rows=77\0seed=3", 34)};
  size_t k = 0;
  for (const std::filesystem::path& f : SourceFiles("deploy/configs", ".textproto")) {
    const std::string text = ReadFileOrDie(f.string());
    seeds.emplace_back(f.stem().string(), text);
    seeds.emplace_back(f.stem().string() + "_set", text + overrides[k++ % overrides.size()]);
  }
  seeds.emplace_back("defaults_set", overrides[0].substr(1));
  return seeds;
}

int TestOne(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> parts = absl::StrSplit(input, '\0');
  const std::string text = parts.front();
  std::vector<std::string> overrides(parts.begin() + 1, parts.end());
  if (overrides.size() > 16) overrides.resize(16);
  absl::StatusOr<v1::ExperimentConfig> config = ParseExperimentConfig(text, overrides, "fuzz");
  if (!config.ok()) {
    FUZZ_CHECK(config.status().code() == absl::StatusCode::kInvalidArgument);
    FUZZ_CHECK(!config.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(SchemaFor(*config).ok());
  FUZZ_CHECK(NumAgents(*config) >= 1);
  (void)EffectiveRateLimiter(*config);
  const std::string saved = ConfigToText(*config);
  absl::StatusOr<v1::ExperimentConfig> back = ParseCompleteExperimentConfig(saved, "saved");
  if (!back.ok()) {
    std::fprintf(stderr, "saved config does not read back: %s\n%s\n",
                 std::string(back.status().message()).c_str(), saved.c_str());
  }
  FUZZ_CHECK(back.ok());
  FUZZ_CHECK(ConfigToText(*back) == saved);
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
