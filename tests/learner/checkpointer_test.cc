// The learner's run directory: checkpoint, resume, corrupt files, the resumed version offset.
#include "learner/checkpointer.h"

#include <filesystem>
#include <fstream>
#include <iterator>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

using ::testing::HasSubstr;

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "rmarl_checkpointer_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// A stand-in algorithm whose whole state is its update count, kept as text in its file.
struct FakeAlgorithm {
  uint64_t updates = 0;
  SaveAlgorithmFn save() {
    return [this](const std::string& path) {
      std::ofstream(path) << updates;
      return absl::OkStatus();
    };
  }
  LoadAlgorithmFn load() {
    return [this](const std::string& path) -> absl::StatusOr<uint64_t> {
      std::ifstream in(path);
      if (!(in >> updates)) return absl::InvalidArgumentError(path + ": unreadable");
      return updates;
    };
  }
};

TEST(CheckpointerTest, AFreshDirectoryResumesNothing) {
  FakeAlgorithm algo;
  Checkpointer c(FreshDir("fresh"), algo.save(), algo.load());
  absl::StatusOr<std::optional<v1::LearnerState>> state = c.Resume();
  ASSERT_TRUE(state.ok()) << state.status();
  EXPECT_FALSE(state->has_value());
  EXPECT_EQ(c.last_checkpoint(), "");
}

TEST(CheckpointerTest, SaveThenResumeRestoresTheCountersAndTheAlgorithm) {
  const std::string dir = FreshDir("roundtrip");
  FakeAlgorithm trained{1234};
  Checkpointer writer(dir, trained.save(), trained.load());
  ASSERT_TRUE(writer.Save({"run-a", 17, 1234, 56789}).ok());
  EXPECT_THAT(writer.last_checkpoint(), HasSubstr(dir + "/algorithm.ckpt at 1234 updates"));

  FakeAlgorithm fresh;
  Checkpointer reader(dir, fresh.save(), fresh.load());
  absl::StatusOr<std::optional<v1::LearnerState>> state = reader.Resume();
  ASSERT_TRUE(state.ok()) << state.status();
  ASSERT_TRUE(state->has_value());
  EXPECT_EQ((*state)->run_id(), "run-a");
  EXPECT_EQ((*state)->weights_version(), 17u);
  EXPECT_EQ((*state)->updates(), 1234u);
  EXPECT_EQ((*state)->env_steps(), 56789u);
  EXPECT_EQ(fresh.updates, 1234u);
  EXPECT_EQ(reader.last_checkpoint(), dir + "/algorithm.ckpt (resumed at 1234 updates)");
}

// A crash in the middle of a save, at each point of the commit: the state resumed and the
// algorithm loaded are always one checkpoint's pair.
TEST(CheckpointerTest, ACrashMidSaveResumesAPair) {
  // Before the state file: the new algorithm was written as the pending file only.
  {
    const std::string dir = FreshDir("crash_before_state");
    FakeAlgorithm algo{100};
    ASSERT_TRUE(Checkpointer(dir, algo.save(), algo.load()).Save({"run", 1, 100, 1000}).ok());
    algo.updates = 200;
    ASSERT_TRUE(algo.save()(dir + "/algorithm.ckpt.pending").ok());
    FakeAlgorithm fresh;
    absl::StatusOr<std::optional<v1::LearnerState>> state =
        Checkpointer(dir, fresh.save(), fresh.load()).Resume();
    ASSERT_TRUE(state.ok() && state->has_value()) << state.status();
    EXPECT_EQ((*state)->updates(), 100u);
    EXPECT_EQ((*state)->env_steps(), 1000u);
    EXPECT_EQ(fresh.updates, 100u);
    EXPECT_FALSE(std::filesystem::exists(dir + "/algorithm.ckpt.pending"));
  }
  // After the state file, before the rename: the new state, the old algorithm.ckpt, and the
  // new algorithm still pending. Resume finishes the rename.
  {
    const std::string dir = FreshDir("crash_before_rename");
    FakeAlgorithm algo{100};
    ASSERT_TRUE(Checkpointer(dir, algo.save(), algo.load()).Save({"run", 1, 100, 1000}).ok());
    std::filesystem::copy_file(dir + "/algorithm.ckpt", dir + "/old.ckpt");
    algo.updates = 200;
    ASSERT_TRUE(Checkpointer(dir, algo.save(), algo.load()).Save({"run", 2, 200, 2000}).ok());
    std::filesystem::rename(dir + "/algorithm.ckpt", dir + "/algorithm.ckpt.pending");
    std::filesystem::rename(dir + "/old.ckpt", dir + "/algorithm.ckpt");
    FakeAlgorithm fresh;
    absl::StatusOr<std::optional<v1::LearnerState>> state =
        Checkpointer(dir, fresh.save(), fresh.load()).Resume();
    ASSERT_TRUE(state.ok() && state->has_value()) << state.status();
    EXPECT_EQ((*state)->env_steps(), 2000u);
    EXPECT_EQ(fresh.updates, 200u);
    EXPECT_FALSE(std::filesystem::exists(dir + "/algorithm.ckpt.pending"));
  }
}

// An algorithm file the state was not written with (another checkpoint's, put back by hand):
// refused, naming both files, instead of training on from the wrong network.
TEST(CheckpointerTest, AMismatchedPairIsRefused) {
  const std::string dir = FreshDir("mismatch");
  FakeAlgorithm algo{100};
  Checkpointer c(dir, algo.save(), algo.load());
  ASSERT_TRUE(c.Save({"run", 1, 100, 1000}).ok());
  algo.updates = 200;
  ASSERT_TRUE(algo.save()(dir + "/algorithm.ckpt").ok());
  FakeAlgorithm fresh;
  absl::StatusOr<std::optional<v1::LearnerState>> state =
      Checkpointer(dir, fresh.save(), fresh.load()).Resume();
  EXPECT_EQ(state.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(state.status().message(), HasSubstr("not a pair"));
  EXPECT_THAT(state.status().message(), HasSubstr(dir + "/learner_state.pb"));
  EXPECT_THAT(state.status().message(), HasSubstr(dir + "/algorithm.ckpt"));
  EXPECT_EQ(fresh.updates, 0u);  // Nothing loaded.
}

TEST(CheckpointerTest, ACorruptStateFileIsDataLossNamingTheFile) {
  const std::string dir = FreshDir("corrupt");
  std::ofstream(dir + "/learner_state.pb") << "\xff\xff\xff not a proto";
  FakeAlgorithm algo;
  absl::StatusOr<std::optional<v1::LearnerState>> state =
      Checkpointer(dir, algo.save(), algo.load()).Resume();
  EXPECT_EQ(state.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(state.status().message(), HasSubstr(dir + "/learner_state.pb"));
}

// Each damaged state file is refused with DataLoss naming what is wrong, never read as an
// empty state (which would restart the run from nothing).
TEST(CheckpointerTest, EmptyTruncatedOrBitFlippedStateFilesAreRefused) {
  const std::string dir = FreshDir("damaged");
  FakeAlgorithm algo{5};
  Checkpointer c(dir, algo.save(), algo.load());
  ASSERT_TRUE(c.Save({"run", 3, 5, 50}).ok());
  std::string good;
  {
    std::ifstream in(dir + "/learner_state.pb", std::ios::binary);
    good.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(good.size(), 20u);
  std::string flipped = good;
  flipped[flipped.size() - 3] ^= 0x10;
  std::string legacy;  // An unframed message, as written before the header existed.
  ASSERT_TRUE(ParseLearnerState(good, "x").ok());
  ParseLearnerState(good, "x")->SerializeToString(&legacy);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "empty"},
      {good.substr(0, 10), "no RMLSTAT1 header"},
      {good.substr(0, good.size() - 1), "truncated"},
      {good + "x", "truncated or padded"},
      {flipped, "CRC mismatch"},
      {legacy, "no RMLSTAT1 header"}};
  for (const auto& [bytes, why] : cases) {
    std::ofstream(dir + "/learner_state.pb", std::ios::binary | std::ios::trunc) << bytes;
    absl::StatusOr<std::optional<v1::LearnerState>> state = c.Resume();
    EXPECT_EQ(state.status().code(), absl::StatusCode::kDataLoss) << why;
    EXPECT_THAT(state.status().message(), HasSubstr(why));
  }
}

TEST(CheckpointerTest, AFailedSaveIsCountedAndKeptForTheStatusUntilOneSucceeds) {
  const std::string dir = FreshDir("failing");
  bool fail = true;
  Checkpointer c(
      dir,
      [&](const std::string& path) {
        if (fail) return absl::InternalError("disk full");
        std::ofstream(path) << "weights";
        return absl::OkStatus();
      },
      [](const std::string&) -> absl::StatusOr<uint64_t> { return 0; });
  EXPECT_FALSE(c.Save({"run", 1, 1, 1}).ok());
  EXPECT_EQ(c.failures(), 1u);
  EXPECT_EQ(c.last_error(), "disk full");
  fail = false;
  EXPECT_TRUE(c.Save({"run", 1, 2, 2}).ok());
  EXPECT_EQ(c.failures(), 1u);
  EXPECT_EQ(c.last_error(), "");
}

TEST(CheckpointerTest, AStateFileNamingAPathOutsideTheRunDirectoryIsRefused) {
  // "..", "." and a NUL (found by fuzz/learner_state_fuzz: the C library would open the name
  // cut at the NUL, another file than the one named) are refused like a path.
  for (const std::string& name :
       {std::string("../elsewhere/algorithm.ckpt"), std::string(".."), std::string("."),
        std::string("algorithm.ckpt\0x", 16), std::string(300, 'a')}) {
    const std::string dir = FreshDir("escape");
    v1::LearnerState s;
    s.set_algorithm_checkpoint(name);
    std::ofstream(dir + "/learner_state.pb", std::ios::binary) << FrameLearnerState(s);
    FakeAlgorithm algo;
    absl::StatusOr<std::optional<v1::LearnerState>> state =
        Checkpointer(dir, algo.save(), algo.load()).Resume();
    EXPECT_EQ(state.status().code(), absl::StatusCode::kDataLoss) << name;
    EXPECT_THAT(state.status().message(), HasSubstr("algorithm_checkpoint"));
  }
}

// The pair matches (the state was written with this very file), but the file does not load:
// the load callback's error, not a fresh start.
TEST(CheckpointerTest, AnUnloadableAlgorithmFileFailsResume) {
  const std::string dir = FreshDir("unloadable");
  FakeAlgorithm algo{5};
  Checkpointer c(
      dir,
      [](const std::string& path) {
        std::ofstream(path) << "garbage";
        return absl::OkStatus();
      },
      algo.load());
  ASSERT_TRUE(c.Save({"run", 1, 5, 50}).ok());
  EXPECT_EQ(c.Resume().status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(FirstVersionAfterResumeTest, SkipsTwoCheckpointIntervalsOfPublications) {
  // Every 1000 updates a checkpoint, every 100 a publication: 10 versions per interval.
  EXPECT_EQ(FirstVersionAfterResume(40, 1000, 100), 60u);
  // 250 / 100 rounds up to 3 publications per interval.
  EXPECT_EQ(FirstVersionAfterResume(7, 250, 100), 13u);
  // Publishing less often than checkpointing: at most one version per interval.
  EXPECT_EQ(FirstVersionAfterResume(3, 10, 100), 5u);
}

}  // namespace
}  // namespace rmarl::learner
