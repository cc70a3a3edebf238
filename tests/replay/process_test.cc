// rmarl-replay as a real process: graceful restart, kill -9, and refusal of corrupt
// checkpoints. Every wait is bounded.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "replay/client.h"
#include "tests/replay/test_util.h"

extern char** environ;

namespace rmarl::replay {
namespace {

using ::testing::HasSubstr;
using namespace ::rmarl::replay::testing;

class Child {
 public:
  // Starts rmarl-replay on a free loopback port; waits (bounded) until it serves.
  bool Start(const std::string& dir, std::vector<std::string> extra = {}) {
    const std::string port_file = dir + "/port";
    std::filesystem::remove(port_file);
    std::vector<std::string> args = {
        RMARL_REPLAY_BINARY, "--listen=127.0.0.1:0", "--checkpoint_dir=" + dir + "/ckpt",
        "--port_file=" + port_file,
        "--set=replay.capacity=5000,replay.checkpoint_interval_s=0,"
        "replay.max_chunk_transitions=500,"
        "replay.rate_limiter.samples_per_insert=1,"
        "replay.rate_limiter.min_size_to_sample=10,"
        "replay.rate_limiter.error_buffer=1e9,actors.chunk_transitions=100,"
        "algorithm.batch_size=10,algorithm.learning_starts=10"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    log_ = dir + "/stderr.log";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) return false;
    for (int i = 0; i < 1000; ++i) {  // Up to 20 s.
      std::ifstream in(port_file);
      int port = 0;
      if (in >> port && port > 0) {
        client_ = std::make_unique<ReplayClient>("127.0.0.1:" + std::to_string(port));
        return client_->WaitReady(absl::Seconds(10)).ok();
      }
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return false;
      }
      absl::SleepFor(absl::Milliseconds(20));
    }
    return false;
  }

  // Sends `sig` and returns the exit code (-signal if killed), waiting at most 30 s.
  int Stop(int sig) {
    if (pid_ <= 0) return exit_code_;
    kill(pid_, sig);
    for (int i = 0; i < 3000; ++i) {
      int status;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      absl::SleepFor(absl::Milliseconds(10));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    return -1000;
  }

  ~Child() { Stop(SIGKILL); }

  ReplayClient& client() { return *client_; }
  int exit_code() const { return exit_code_; }
  std::string Log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  pid_t pid_ = -1;
  int exit_code_ = 0;
  std::string log_;
  std::unique_ptr<ReplayClient> client_;
};

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "rmarl_proc_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Inserts chunks [first_seq, first_seq + n) of `rows` rows for actor 1; returns acks' codes.
std::vector<int> Insert(ReplayClient& client, uint64_t first_seq, int n, int rows,
                        bool accept_gap = false) {
  const v1::Schema schema = SchemaFor("simple_spread");
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  auto stream = client.stub().Insert(&context);
  std::vector<int> codes;
  for (int i = 0; i < n; ++i) {
    v1::InsertRequest r;
    *r.mutable_chunk() = MakeChunk(schema, 1, first_seq + i, rows, (first_seq + i) * rows);
    r.set_accept_gap(accept_gap);
    v1::InsertAck ack;
    if (!stream->Write(r) || !stream->Read(&ack)) break;
    codes.push_back(ack.status().code());
  }
  stream->WritesDone();
  stream->Finish();
  return codes;
}

void SampleSome(ReplayClient& client, int batches) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  v1::SampleRequest request;
  request.set_batch_size(10);
  request.set_num_batches(batches);
  auto reader = client.stub().Sample(&context, request);
  v1::SampleBatch batch;
  while (reader->Read(&batch)) {
  }
  ASSERT_TRUE(reader->Finish().ok());
}

TEST(ReplayProcessTest, SigtermThenRestartKeepsEveryTransitionAndCounter) {
  const std::string dir = FreshDir("sigterm");
  Child server;
  ASSERT_TRUE(server.Start(dir)) << server.Log();
  EXPECT_EQ(Insert(server.client(), 0, 30, 100), std::vector<int>(30, 0));  // 3000 transitions.
  SampleSome(server.client(), 7);
  v1::ReplayInfo before = *server.client().Info();
  EXPECT_EQ(server.Stop(SIGTERM), 0) << server.Log();

  Child again;
  ASSERT_TRUE(again.Start(dir)) << again.Log();
  v1::ReplayInfo after = *again.client().Info();
  EXPECT_TRUE(after.restored());
  EXPECT_EQ(after.size(), 3000);
  EXPECT_EQ(after.total_inserts(), before.total_inserts());
  EXPECT_EQ(after.total_sampled(), 70u);
  EXPECT_EQ(after.rate_limiter().inserts(), before.rate_limiter().inserts());
  EXPECT_EQ(after.rate_limiter().samples(), before.rate_limiter().samples());
  ASSERT_EQ(after.actors_size(), 1);
  EXPECT_EQ(after.actors(0).last_sequence(), 29u);
  // The sequence table survived: a resent chunk is a duplicate, the next one is new.
  EXPECT_EQ(Insert(again.client(), 29, 2, 100), (std::vector<int>{0, 0}));
  EXPECT_EQ(again.client().Info()->size(), 3100);
  EXPECT_EQ(again.Stop(SIGTERM), 0);
}

TEST(ReplayProcessTest, KillNineLosesAtMostWhatCameAfterTheLastCheckpoint) {
  const std::string dir = FreshDir("kill9");
  Child server;
  ASSERT_TRUE(server.Start(dir)) << server.Log();
  Insert(server.client(), 0, 10, 100);
  ASSERT_TRUE(server.client().Checkpoint().ok());
  Insert(server.client(), 10, 5, 100);
  EXPECT_EQ(server.client().Info()->size(), 1500);
  EXPECT_EQ(server.Stop(SIGKILL), -SIGKILL);

  Child again;
  ASSERT_TRUE(again.Start(dir)) << again.Log();
  const v1::ReplayInfo info = *again.client().Info();
  EXPECT_EQ(info.size(), 1000);
  EXPECT_EQ(info.actors(0).last_sequence(), 9u);
  // The writer's next chunk (15) reveals the loss; it is refused until the writer says so.
  EXPECT_EQ(Insert(again.client(), 15, 1, 100),
            std::vector<int>{static_cast<int>(absl::StatusCode::kOutOfRange)});
  EXPECT_EQ(Insert(again.client(), 15, 1, 100, /*accept_gap=*/true), std::vector<int>{0});
  EXPECT_EQ(again.client().Info()->size(), 1100);
  EXPECT_EQ(again.Stop(SIGTERM), 0);
}

TEST(ReplayProcessTest, CorruptCheckpointRefusesToStartAndFreshMovesItAside) {
  const std::string dir = FreshDir("corrupt");
  {
    Child server;
    ASSERT_TRUE(server.Start(dir)) << server.Log();
    Insert(server.client(), 0, 5, 100);
    ASSERT_EQ(server.Stop(SIGTERM), 0);
  }
  const std::string ckpt = dir + "/ckpt/replay.ckpt";
  {
    const auto size = std::filesystem::file_size(ckpt);
    std::fstream f(ckpt, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));  // Inside the rows.
    f.put('\x7f');
  }
  Child refused;
  EXPECT_FALSE(refused.Start(dir));
  EXPECT_EQ(refused.exit_code(), 1);
  EXPECT_THAT(refused.Log(), HasSubstr("corrupt"));
  EXPECT_THAT(refused.Log(), HasSubstr("--fresh"));

  Child fresh;
  ASSERT_TRUE(fresh.Start(dir, {"--fresh"})) << fresh.Log();
  EXPECT_EQ(fresh.client().Info()->size(), 0);
  int discarded = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/ckpt")) {
    discarded += e.path().filename().string().rfind("replay.ckpt.discarded-", 0) == 0;
  }
  EXPECT_EQ(discarded, 1);
  EXPECT_EQ(fresh.Stop(SIGTERM), 0);
}

TEST(ReplayProcessTest, BadFlagsAndConfigsFailFastNamingTheField) {
  const std::string dir = FreshDir("badflags");
  Child bad;
  EXPECT_FALSE(bad.Start(dir, {"--set=replay.capacity=-1"}));
  EXPECT_EQ(bad.exit_code(), 1);
  EXPECT_THAT(bad.Log(), HasSubstr("replay.capacity"));
  Child unknown;
  std::ofstream(dir + "/bad.textproto") << "replay { capcity: 5 }\n";
  EXPECT_FALSE(unknown.Start(dir, {"--config=" + dir + "/bad.textproto"}));
  EXPECT_THAT(unknown.Log(), HasSubstr("capcity"));
}

}  // namespace
}  // namespace rmarl::replay
