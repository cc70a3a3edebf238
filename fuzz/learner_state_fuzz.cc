// Harness: a learner run directory's learner_state.pb, read by Checkpointer::Resume (framing,
// CRC, the message, the algorithm file's name). The first input byte picks a mode: odd
// re-frames the rest (magic, CRC, length recomputed) so the message itself is fuzzed; even
// takes the rest as the file. Properties: nothing crashes; a state is accepted only with
// a frame that matches, and the algorithm file it names is a plain file name inside the run
// directory (no '/', not "." or "..", no NUL).
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "fuzz/fuzz_util.h"
#include "learner/checkpointer.h"

namespace rmarl::fuzz {
namespace {

const std::string& RunDir() {
  static const std::string* dir = new std::string(ScratchSubdir("state"));
  return *dir;
}

Seeds MakeSeeds() {
  Seeds seeds;
  v1::LearnerState state;
  state.set_run_id("simple_spread-RMADDPG-seed1");
  state.set_weights_version(412);
  state.set_updates(60'000);
  state.set_env_steps(6'000'000);
  state.set_unix_time_ms(1'781'000'000'000);
  state.set_algorithm_checkpoint(learner::kAlgorithmFile);
  seeds.emplace_back("state_framed", std::string("\x00", 1) + learner::FrameLearnerState(state));
  seeds.emplace_back("state_message", std::string("\x01", 1) + state.SerializeAsString());
  seeds.emplace_back("empty", std::string("\x00", 1));
  return seeds;
}

int TestOne(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) {
    v1::LearnerState state;
    if (!state.ParseFromString(bytes)) return 0;
    bytes = learner::FrameLearnerState(state);
  }
  {
    std::ofstream out(RunDir() + "/" + learner::kLearnerStateFile, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  std::string loaded;
  learner::Checkpointer checkpointer(
      RunDir(), [](const std::string&) { return absl::OkStatus(); },
      [&loaded](const std::string& path) -> absl::StatusOr<uint64_t> {
        loaded = path;
        return 7;
      });
  absl::StatusOr<std::optional<v1::LearnerState>> state = checkpointer.Resume();
  if (!state.ok()) {
    FUZZ_CHECK(!state.status().message().empty());
    return 0;
  }
  FUZZ_CHECK(state->has_value());  // The file exists, so "fresh" is not an answer.
  const std::string prefix = RunDir() + "/";
  FUZZ_CHECK(loaded.size() > prefix.size() && loaded.compare(0, prefix.size(), prefix) == 0);
  const std::string name = loaded.substr(prefix.size());
  FUZZ_CHECK(name == (*state)->algorithm_checkpoint());
  FUZZ_CHECK(name.find('/') == std::string::npos && name.find('\0') == std::string::npos);
  FUZZ_CHECK(name != "." && name != "..");
  FUZZ_CHECK((*state)->updates() == 7);
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
