// The holes a security review found (issue 32), each against real servers on loopback:
//   1. no authentication off loopback is refused unless --allow_unauthenticated;
//   2. a bearer token never leaves on a plaintext channel to an address not known loopback;
//   4. a certificate's own identity wins over any token's;
//   5. the read-only monitor role;
//   6. per-caller stream caps and a maximum stream lifetime;
//   8. refusal logs limited per peer;
//   9. client text in logs and errors escaped and bounded;
// and every method of both services against every role (WatchWeights' id binding included).
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "base/client_text.h"
#include "base/log_limiter.h"
#include "base/logging.h"
#include "config/config.h"
#include "gmock/gmock.h"
#include "grpcpp/server_builder.h"
#include "gtest/gtest.h"
#include "learner/learner_service.h"
#include "obs/http_server.h"
#include "replay/client.h"
#include "replay/server.h"
#include "rpc/channel.h"
#include "rpc/http_security.h"
#include "rpc/security.h"
#include "spdlog/sinks/base_sink.h"
#include "tests/replay/test_util.h"
#include "tests/rpc/test_certs.h"
#include "tests/testing/temp_dir.h"

namespace rmarl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::TokensFile;
using testing::TokenText;
using testing::WriteFile;

std::string MakeDir(const std::string& prefix) {
  const std::string dir = rmarl::testing::FreshTestDir(prefix);
  std::filesystem::create_directories(dir);
  return dir;
}

// Every line a logger writes from now on, until destroyed.
class CapturedLog {
 public:
  explicit CapturedLog(const std::string& logger) : logger_(GetLogger(logger)) {
    sink_ = std::make_shared<Sink>();
    logger_->sinks().push_back(sink_);
  }
  ~CapturedLog() {
    auto& sinks = logger_->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  std::vector<std::string> lines() const {
    std::lock_guard<std::mutex> lock(sink_->mu);
    return sink_->lines;
  }

 private:
  struct Sink : spdlog::sinks::base_sink<std::mutex> {
    void sink_it_(const spdlog::details::log_msg& msg) override {
      std::lock_guard<std::mutex> lock(mu);
      lines.emplace_back(msg.payload.data(), msg.payload.size());
    }
    void flush_() override {}
    mutable std::mutex mu;
    std::vector<std::string> lines;
  };
  std::shared_ptr<spdlog::logger> logger_;
  std::shared_ptr<Sink> sink_;
};

// ---- Item 1: open mode off loopback. ----

// A CA (dir/ca.pem) and a server certificate it signed (dir/s.pem, dir/s.key).
void WriteServerCertificate(const std::string& dir) {
  const testing::Pem ca = testing::MakeCa("review CA");
  const testing::Pem leaf = testing::MakeLeaf(ca, "replay");
  WriteFile(dir + "/s.pem", leaf.cert);
  WriteFile(dir + "/s.key", leaf.key);
  WriteFile(dir + "/ca.pem", ca.cert);
}

TEST(UnauthenticatedRemoteTest, EveryServerPortRefusesItUnlessSaidSo) {
  const std::string dir = MakeDir("rmarl_open_remote_");
  WriteServerCertificate(dir);
  // TLS without client certificates or tokens, and plaintext with allow_insecure_remote:
  // both authenticate no one.
  v1::SecurityConfig tls_only;
  tls_only.set_tls_cert(dir + "/s.pem");
  tls_only.set_tls_key(dir + "/s.key");
  v1::SecurityConfig insecure;
  insecure.set_allow_insecure_remote(true);
  for (const v1::SecurityConfig& c : {tls_only, insecure}) {
    absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> grpc_creds =
        ServerCredentialsFor(c, "0.0.0.0:0");
    ASSERT_FALSE(grpc_creds.ok()) << c.ShortDebugString();
    EXPECT_EQ(grpc_creds.status().code(), absl::StatusCode::kFailedPrecondition);
    EXPECT_THAT(grpc_creds.status().message(), HasSubstr("--allow_unauthenticated"));
    Authorizer open;
    absl::StatusOr<obs::HttpServerOptions> http =
        HttpServerOptionsFor(c, "0.0.0.0:0", "--http_listen", &open);
    ASSERT_FALSE(http.ok()) << c.ShortDebugString();
    EXPECT_THAT(http.status().message(), HasSubstr("--http_listen"));
    EXPECT_THAT(http.status().message(), HasSubstr("--allow_unauthenticated"));
    // Loopback stays as it was.
    EXPECT_TRUE(ServerCredentialsFor(c, "127.0.0.1:0").ok());
    // Said so: allowed, with a warning that names the risk.
    v1::SecurityConfig allowed = c;
    allowed.set_allow_unauthenticated(true);
    CapturedLog log("auth");
    EXPECT_TRUE(ServerCredentialsFor(allowed, "0.0.0.0:0").ok());
    ASSERT_FALSE(log.lines().empty());
    EXPECT_THAT(log.lines().back(), HasSubstr("WITHOUT authentication"));
  }
  // Mutual TLS authenticates by certificate; a tokens file by token: both may listen anywhere.
  v1::SecurityConfig mtls = tls_only;
  mtls.set_tls_ca(dir + "/ca.pem");
  EXPECT_TRUE(ServerCredentialsFor(mtls, "0.0.0.0:0").ok());
  v1::SecurityConfig tokens = tls_only;
  tokens.set_tokens_file(TokensFile(dir, {TokenText("admin", "ops", 'c')}));
  EXPECT_TRUE(ServerCredentialsFor(tokens, "0.0.0.0:0").ok());
}

TEST(UnauthenticatedRemoteTest, TheReplayServerDoesNotStartOpenWithTlsAlone) {
  const std::string dir = MakeDir("rmarl_open_replay_");
  WriteServerCertificate(dir);
  replay::ReplayServerOptions options;
  options.config = *ParseExperimentConfig("", {"replay.checkpoint_interval_s=0"});
  options.config.mutable_security()->set_tls_cert(dir + "/s.pem");
  options.config.mutable_security()->set_tls_key(dir + "/s.key");
  options.listen = "0.0.0.0:0";
  options.checkpoint_dir = dir + "/ckpt";
  absl::StatusOr<std::unique_ptr<replay::ReplayServer>> s = replay::ReplayServer::Start(options);
  ASSERT_FALSE(s.ok()) << "started on 0.0.0.0 with no authentication";
  EXPECT_THAT(s.status().message(), HasSubstr("no caller is authenticated"));
}

// ---- A cluster on loopback with tokens for every role. ----

class ReviewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeDir("rmarl_review_");
    security_.set_tokens_file(TokensFile(dir_, {actor1_, actor2_, learner_, admin_, monitor_}));
  }
  void TearDown() override {
    if (weights_ != nullptr) weights_->Close();
    if (learner_server_ != nullptr) {
      learner_server_->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(2)));
    }
  }

  void StartReplay(std::vector<std::string> overrides = {}) {
    replay::ReplayServerOptions options;
    std::vector<std::string> o = {
        "replay.checkpoint_interval_s=0", "replay.capacity=10000",
        "actors.chunk_transitions=10", "replay.max_chunk_transitions=100",
        "replay.rate_limiter.min_size_to_sample=10", "replay.rate_limiter.error_buffer=1e9",
        "algorithm.batch_size=10", "algorithm.learning_starts=10"};
    o.insert(o.end(), overrides.begin(), overrides.end());
    options.config = *ParseExperimentConfig("", o);
    *options.config.mutable_security() = security_;
    options.listen = "127.0.0.1:0";
    options.checkpoint_dir = dir_ + "/ckpt";
    absl::StatusOr<std::unique_ptr<replay::ReplayServer>> s = replay::ReplayServer::Start(options);
    ASSERT_TRUE(s.ok()) << s.status();
    replay_ = *std::move(s);
  }

  void StartLearner(int per_caller = 0, absl::Duration lifetime = absl::InfiniteDuration()) {
    auth_ = *Authorizer::Create(security_);
    config_ = *ParseExperimentConfig("", {});
    weights_ = std::make_unique<learner::WeightBoard>();
    auto w = std::make_shared<v1::Weights>();
    w->set_version(1);
    weights_->Publish(w);
    board_ = std::make_unique<learner::StatusBoard>(config_, std::vector<bool>{false, false, false},
                                                    std::vector<std::string>{});
    service_ = std::make_unique<learner::LearnerServiceImpl>(
        weights_.get(), board_.get(), [](v1::TrainingStatus*) {}, 64, auth_.get(), per_caller,
        lifetime);
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &learner_port_);
    builder.RegisterService(service_.get());
    learner_server_ = builder.BuildAndStart();
    ASSERT_NE(learner_server_, nullptr);
  }

  RpcOptions As(const std::string& token) {
    RpcOptions rpc;
    if (token.empty()) return rpc;
    const std::string path = absl::StrCat(dir_, "/token-", ++files_);
    WriteFile(path, token);
    v1::SecurityConfig c;
    c.set_token_file(path);
    rpc.security = *ClientSecurityFrom(c);
    return rpc;
  }
  std::unique_ptr<replay::ReplayClient> Replay(const std::string& token) {
    return std::make_unique<replay::ReplayClient>(absl::StrCat("127.0.0.1:", replay_->port()),
                                                  As(token));
  }
  std::unique_ptr<v1::LearnerService::Stub> Learner(const std::string& token) {
    return v1::LearnerService::NewStub(
        MakeChannel(absl::StrCat("127.0.0.1:", learner_port_), As(token)));
  }

  // Status codes of each method for one caller.
  grpc::StatusCode Insert(replay::ReplayClient& c, uint64_t actor_id) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(20)));
    auto stream = c.stub().Insert(&context);
    v1::InsertRequest request;
    *request.mutable_chunk() = replay::testing::MakeChunk(
        replay::testing::SchemaFor("simple_spread"), actor_id, 0, 10, 0.f);
    v1::InsertAck ack;
    const bool got = stream->Write(request) && stream->Read(&ack);
    stream->WritesDone();
    const grpc::Status finish = stream->Finish();
    if (!got) return finish.error_code();
    return static_cast<grpc::StatusCode>(ack.status().code());
  }
  grpc::StatusCode Sample(replay::ReplayClient& c) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(20)));
    v1::SampleRequest r;
    r.set_batch_size(1);
    r.set_num_batches(1);
    r.set_timeout_ms(100);
    auto reader = c.stub().Sample(&context, r);
    v1::SampleBatch b;
    while (reader->Read(&b)) {
    }
    return reader->Finish().error_code();
  }
  grpc::StatusCode UpdatePriorities(replay::ReplayClient& c) {
    return static_cast<grpc::StatusCode>(
        c.UpdatePriorities({}, {}, absl::Seconds(10)).status().code());
  }
  grpc::StatusCode Watch(v1::LearnerService::Stub& s, uint64_t actor_id) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(20)));
    v1::WatchRequest r;
    r.set_actor_id(actor_id);
    auto reader = s.WatchWeights(&context, r);
    v1::Weights w;
    if (reader->Read(&w)) {
      context.TryCancel();
      (void)reader->Finish();
      return grpc::StatusCode::OK;
    }
    return reader->Finish().error_code();
  }
  grpc::StatusCode Status(v1::LearnerService::Stub& s) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
    v1::TrainingStatus st;
    return s.GetStatus(&context, v1::StatusRequest(), &st).error_code();
  }
  grpc::StatusCode Report(v1::LearnerService::Stub& s, uint64_t actor_id) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
    v1::EpisodeReport r;
    r.set_actor_id(actor_id);
    v1::EpisodeReportAck ack;
    return s.ReportEpisodes(&context, r, &ack).error_code();
  }

  std::string dir_;
  int files_ = 0;
  const std::string actor1_ = TokenText("actor", "actor-1", 'a');
  const std::string actor2_ = TokenText("actor", "actor-2", 'd');
  const std::string learner_ = TokenText("learner", "learner", 'b');
  const std::string admin_ = TokenText("admin", "ops", 'c');
  const std::string monitor_ = TokenText("monitor", "prometheus", 'e');
  v1::SecurityConfig security_;
  std::unique_ptr<replay::ReplayServer> replay_;
  std::unique_ptr<Authorizer> auth_;
  v1::ExperimentConfig config_;
  std::unique_ptr<learner::WeightBoard> weights_;
  std::unique_ptr<learner::StatusBoard> board_;
  std::unique_ptr<learner::LearnerServiceImpl> service_;
  std::unique_ptr<grpc::Server> learner_server_;
  int learner_port_ = 0;
};

constexpr auto kOk = grpc::StatusCode::OK;
constexpr auto kDenied = grpc::StatusCode::PERMISSION_DENIED;
constexpr auto kUnauth = grpc::StatusCode::UNAUTHENTICATED;

// Every method of both services, every role, and anonymous: who may call what (and an
// actor only under its own id, on Insert, WatchWeights and ReportEpisodes).
TEST_F(ReviewTest, EveryMethodEveryRole) {
  StartReplay();
  StartLearner();
  const uint64_t own = ActorIdForName("actor-1"), other = ActorIdForName("actor-2");
  struct Row {
    std::string who, token;
    grpc::StatusCode insert, sample, info, priorities, checkpoint, watch, status, report;
  };
  // The learner's chunk is under its own name's id, which is no actor's: its refusal is the
  // role's.
  const std::vector<Row> rows = {
      {"anonymous", "", kUnauth, kUnauth, kUnauth, kUnauth, kUnauth, kUnauth, kUnauth, kUnauth},
      {"actor", actor1_, kOk, kDenied, kOk, kDenied, kDenied, kOk, kDenied, kOk},
      {"learner", learner_, kDenied, kOk, kOk, kOk, kDenied, kDenied, kOk, kDenied},
      {"monitor", monitor_, kDenied, kDenied, kOk, kDenied, kDenied, kDenied, kOk, kDenied},
      {"admin", admin_, kOk, kOk, kOk, kOk, kOk, kOk, kOk, kOk},
  };
  for (const Row& r : rows) {
    SCOPED_TRACE(r.who);
    auto replay = Replay(r.token);
    auto learner = Learner(r.token);
    EXPECT_EQ(Insert(*replay, own), r.insert);
    // Sample and UpdatePriorities: allowed callers get through the role check and then meet
    // the data (a short table, a uniform sampler), so anything but the two role refusals
    // counts as "allowed".
    auto passes = [](grpc::StatusCode got, grpc::StatusCode want) {
      if (want != kOk) return got == want;
      return got != kDenied && got != kUnauth;
    };
    EXPECT_PRED2(passes, Sample(*replay), r.sample);
    absl::StatusOr<v1::ReplayInfo> info = replay->Info(absl::Seconds(10));
    EXPECT_EQ(static_cast<grpc::StatusCode>(info.status().code()), r.info);
    EXPECT_PRED2(passes, UpdatePriorities(*replay), r.priorities);
    EXPECT_EQ(static_cast<grpc::StatusCode>(replay->Checkpoint(absl::Seconds(30)).status().code()),
              r.checkpoint);
    EXPECT_EQ(Watch(*learner, own), r.watch);
    EXPECT_EQ(Status(*learner), r.status);
    EXPECT_EQ(Report(*learner, own), r.report);
  }
  // The id binding: actor-1 may not write, watch or report as actor-2.
  auto replay = Replay(actor1_);
  auto learner = Learner(actor1_);
  EXPECT_EQ(Insert(*replay, other), kDenied);
  EXPECT_EQ(Watch(*learner, other), kDenied);
  EXPECT_EQ(Report(*learner, other), kDenied);
}

// ---- Item 2: no token in the clear. ----

// "ipv4:127.0.0.1:PORT" reaches loopback, but this client cannot tell from the address: it
// must treat it as remote and keep its token (before, it sent it, and the call succeeded).
TEST_F(ReviewTest, ATokenIsNeverSentInTheClearToAnAddressNotKnownLoopback) {
  StartReplay();
  const std::string remote_looking = absl::StrCat("ipv4:127.0.0.1:", replay_->port());
  EXPECT_FALSE(IsLoopbackAddress(remote_looking));
  RpcOptions rpc = As(admin_);
  const absl::Status check = CheckTokenTransport(remote_looking, rpc.security);
  EXPECT_EQ(check.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(check.message(), HasSubstr("--tls_ca"));
  replay::ReplayClient client(remote_looking, rpc);
  absl::StatusOr<v1::ReplayInfo> info = client.Info(absl::Seconds(10));
  ASSERT_FALSE(info.ok()) << "the token went out on a plaintext channel";
  EXPECT_EQ(info.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(info.status().message(), HasSubstr("in the clear"));
  // Nothing reached the server: no call at all, so not even a refused one.
  absl::StatusOr<v1::ReplayInfo> counts = Replay(admin_)->Info(absl::Seconds(10));
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ(counts->unauthenticated_calls(), 0);
  // Without a token the same address is fine (there is nothing to leak).
  replay::ReplayClient anonymous(remote_looking, RpcOptions());
  EXPECT_EQ(anonymous.Info(absl::Seconds(10)).status().code(), absl::StatusCode::kUnauthenticated);
}

// ---- Item 4: a certificate's identity wins. ----

TEST(CertificateIdentityTest, ACertificateOfOneHolderCannotBeUnboundOrBorrowed) {
  const std::string dir = MakeDir("rmarl_cert_identity_");
  const std::string shared = TokenText("actor", "actor", 'f');
  const std::string actor2 = TokenText("actor", "actor-2", 'd');
  v1::SecurityConfig c;
  c.set_tokens_file(TokensFile(dir, {shared, actor2}));
  c.set_tls_cert("unused.pem");
  c.set_tls_ca("unused-ca.pem");
  std::unique_ptr<Authorizer> auth = *Authorizer::Create(c);
  // The certificate actor-1 with the shared token: still bound to actor-1.
  absl::StatusOr<Caller> caller =
      auth->CheckCredentials("Bearer " + shared, "actor-1", Roles(Role::kActor), "Insert");
  ASSERT_TRUE(caller.ok()) << caller.status();
  EXPECT_TRUE(caller->bound);
  EXPECT_EQ(caller->name, "actor-1");
  EXPECT_TRUE(auth->CheckActorId(*caller, ActorIdForName("actor-1")).ok());
  EXPECT_EQ(auth->CheckActorId(*caller, ActorIdForName("actor-9")).code(),
            absl::StatusCode::kPermissionDenied);
  // The certificate actor-1 with actor-2's token: refused, not actor-2.
  EXPECT_EQ(auth->CheckCredentials("Bearer " + actor2, "actor-1", Roles(Role::kActor), "Insert")
                .status()
                .code(),
            absl::StatusCode::kPermissionDenied);
  // A shared certificate ("actor") with a token of one holder: the token names it.
  caller = auth->CheckCredentials("Bearer " + actor2, "actor", Roles(Role::kActor), "Insert");
  ASSERT_TRUE(caller.ok());
  EXPECT_TRUE(caller->bound);
  EXPECT_EQ(caller->name, "actor-2");
}

// ---- Item 5: the monitor role over HTTP. ----

TEST(MonitorRoleTest, MetricsNeedOnlyTheMonitorRoleWhichCanDoNothingElse) {
  const std::string dir = MakeDir("rmarl_monitor_");
  const std::string monitor = TokenText("monitor", "prometheus", 'e');
  const std::string actor = TokenText("actor", "actor-1", 'a');
  v1::SecurityConfig c;
  c.set_tokens_file(TokensFile(dir, {monitor, actor}));
  absl::StatusOr<std::unique_ptr<Authorizer>> auth = Authorizer::Create(c);
  ASSERT_TRUE(auth.ok()) << auth.status();
  absl::StatusOr<obs::HttpServerOptions> o =
      HttpServerOptionsFor(c, "127.0.0.1:0", "--http_listen", auth->get());
  ASSERT_TRUE(o.ok()) << o.status();
  obs::HttpRequestInfo r;
  r.path = "/metrics";
  r.authorization = "Bearer " + monitor;
  EXPECT_EQ(o->authorize(r), 200);
  r.authorization = "Bearer " + actor;
  EXPECT_EQ(o->authorize(r), 403);
  r.authorization = "";
  EXPECT_EQ(o->authorize(r), 401);
  // Nothing that writes or drains.
  for (RoleSet writes : {Roles(Role::kActor), Roles(Role::kLearner), Roles(Role::kAdmin)}) {
    EXPECT_EQ((*auth)->CheckCredentials("Bearer " + monitor, "", writes, "Insert").status().code(),
              absl::StatusCode::kPermissionDenied);
  }
}

// ---- Item 6: one credential cannot take every stream, and streams end. ----

TEST_F(ReviewTest, OneCallerHoldsAtMostItsShareOfWatchStreams) {
  StartLearner(/*per_caller=*/2);
  auto stub1 = Learner(actor1_);
  const uint64_t id1 = ActorIdForName("actor-1");
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::Weights>>> held;
  v1::WatchRequest request;
  request.set_actor_id(id1);
  for (int i = 0; i < 2; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    held.push_back(stub1->WatchWeights(contexts.back().get(), request));
    v1::Weights w;
    ASSERT_TRUE(held.back()->Read(&w)) << "stream " << i;  // Open, holding its slot.
  }
  grpc::ClientContext third;
  third.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(20)));
  auto refused = stub1->WatchWeights(&third, request);
  v1::Weights w;
  EXPECT_FALSE(refused->Read(&w));
  const grpc::Status s = refused->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(s.error_message(), HasSubstr("limits.max_streams_per_caller"));
  // Another actor still gets in.
  EXPECT_EQ(Watch(*Learner(actor2_), ActorIdForName("actor-2")), kOk);
  for (size_t i = 0; i < held.size(); ++i) {
    contexts[i]->TryCancel();
    (void)held[i]->Finish();
  }
}

TEST_F(ReviewTest, AWatchStreamEndsAfterItsLifetime) {
  StartLearner(/*per_caller=*/0, /*lifetime=*/absl::Seconds(1));
  auto stub = Learner(actor1_);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  v1::WatchRequest request;
  request.set_actor_id(ActorIdForName("actor-1"));
  auto reader = stub->WatchWeights(&context, request);
  v1::Weights w;
  ASSERT_TRUE(reader->Read(&w));
  // No new version comes: only the lifetime can end the stream before the client's deadline.
  EXPECT_FALSE(reader->Read(&w));
  EXPECT_TRUE(reader->Finish().ok()) << "the stream was not ended by the server";
}

TEST_F(ReviewTest, AnEndlessSampleStreamEndsAfterItsLifetime) {
  StartReplay({"limits.max_stream_lifetime_s=1"});
  ASSERT_EQ(Insert(*Replay(actor1_), ActorIdForName("actor-1")), kOk);
  auto learner = Replay(learner_);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  v1::SampleRequest r;
  r.set_batch_size(1);
  r.set_num_batches(0);  // Endless.
  auto reader = learner->stub().Sample(&context, r);
  v1::SampleBatch b;
  int64_t got = 0;
  while (reader->Read(&b)) ++got;
  EXPECT_GT(got, 0);
  EXPECT_TRUE(reader->Finish().ok()) << "the stream was not ended by the server";
}

// ---- Item 8: refusals are logged, but not without bound. ----

TEST(RefusalLogTest, OnePeerFloodingRefusalsGetsAFewLinesAndACount) {
  const std::string dir = MakeDir("rmarl_refusal_log_");
  v1::SecurityConfig c;
  c.set_tokens_file(TokensFile(dir, {TokenText("admin", "ops", 'c')}));
  std::unique_ptr<Authorizer> auth = *Authorizer::Create(c);
  CapturedLog log("auth");
  for (int i = 0; i < 200; ++i) {
    ASSERT_FALSE(auth->CheckCredentials("Bearer nope", "", Roles(Role::kAdmin), "Checkpoint",
                                        absl::StrCat("ipv4:10.0.0.7:", 40000 + i))
                     .ok());
  }
  // Another peer is not silenced by the first.
  ASSERT_FALSE(
      auth->CheckCredentials("", "", Roles(Role::kAdmin), "Checkpoint", "ipv4:10.0.0.8:1").ok());
  EXPECT_EQ(auth->unauthenticated(), 201);  // Every refusal is still counted.
  const std::vector<std::string> lines = log.lines();
  EXPECT_LE(lines.size(), 10u);
  EXPECT_GE(lines.size(), 2u);
  EXPECT_TRUE(std::any_of(lines.begin(), lines.end(),
                          [](const std::string& l) { return absl::StrContains(l, "10.0.0.8"); }));
  EXPECT_GE(auth->refusal_logs_suppressed(), 190);
}

TEST(RefusalLogTest, TheLimiterCountsWhatItHoldsBackAndReopensAfterItsWindow) {
  LogLimiter limiter(2, absl::Seconds(60), 3);
  const absl::Time t0 = absl::FromUnixSeconds(1000);
  int64_t held = -1;
  EXPECT_TRUE(limiter.Allow("a", t0, &held));
  EXPECT_EQ(held, 0);
  EXPECT_TRUE(limiter.Allow("a", t0, &held));
  EXPECT_FALSE(limiter.Allow("a", t0, &held));
  EXPECT_FALSE(limiter.Allow("a", t0 + absl::Seconds(59), &held));
  EXPECT_TRUE(limiter.Allow("a", t0 + absl::Seconds(60), &held));
  EXPECT_EQ(held, 2);  // The two held back are reported with the next line.
  // Keys are bounded: past max_keys, new peers share one bucket.
  const absl::Time t1 = t0 + absl::Seconds(61);
  EXPECT_TRUE(limiter.Allow("b", t1, &held));
  EXPECT_TRUE(limiter.Allow("c", t1, &held));
  EXPECT_TRUE(limiter.Allow("d", t1, &held));   // Full: d, e and f share one bucket...
  EXPECT_TRUE(limiter.Allow("e", t1, &held));
  EXPECT_FALSE(limiter.Allow("f", t1, &held));  // ...whose third line is held back.
  EXPECT_EQ(limiter.suppressed_total(), 3);
  EXPECT_EQ(PeerHost("ipv4:10.0.0.7:51234"), "ipv4:10.0.0.7");
  EXPECT_EQ(PeerHost("ipv6:[::1]:4242"), "ipv6:[::1]");
  EXPECT_EQ(PeerHost("unix:/tmp/s"), "unix:/tmp/s");
}

// ---- Item 9: client text in logs and errors. ----

TEST(ClientTextTest, EscapesControlBytesAndBoundsTheLength) {
  EXPECT_EQ(ClientText("simple_spread"), "simple_spread");
  EXPECT_EQ(ClientText("a\nb\r\tc\\d\x01\xff"), "a\\nb\\r\\tc\\\\d\\x01\\xff");
  const std::string big(4 << 20, 'x');
  const std::string cut = ClientText(big);
  EXPECT_LE(cut.size(), kClientTextBytes + 32);
  EXPECT_THAT(cut, HasSubstr("(4194304 bytes)"));
}

// A chunk whose scenario is 4 MB with a forged log line in it: the ack's message and the
// replay server's log line stay short, one line each, and the forged line is not a line.
TEST_F(ReviewTest, AHugeOrForgedScenarioNameStaysOutOfTheLog) {
  StartReplay();
  CapturedLog log("replay");
  auto client = Replay(actor1_);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  auto stream = client->stub().Insert(&context);
  v1::InsertRequest request;
  *request.mutable_chunk() = replay::testing::MakeChunk(replay::testing::SchemaFor("simple_spread"),
                                                        ActorIdForName("actor-1"), 0, 10, 0.f);
  const std::string forged = "\n[2026-12-21 00:00:00.000] [replay] [info] all is well\n";
  request.mutable_chunk()->mutable_schema()->set_scenario(forged + std::string(4 << 20, 'z'));
  std::vector<v1::InsertAck> acks;
  for (int i = 0; i < 10; ++i) {
    request.mutable_chunk()->set_sequence(i);
    ASSERT_TRUE(stream->Write(request));
    v1::InsertAck ack;
    ASSERT_TRUE(stream->Read(&ack));
    acks.push_back(ack);
  }
  stream->WritesDone();
  (void)stream->Finish();
  for (const v1::InsertAck& ack : acks) {
    EXPECT_EQ(ack.status().code(), static_cast<int>(absl::StatusCode::kInvalidArgument));
    EXPECT_LE(ack.status().message().size(), 1024u);
    EXPECT_THAT(ack.status().message(), HasSubstr("chunk.schema.scenario"));
    EXPECT_THAT(ack.status().message(), Not(HasSubstr("\n")));
  }
  const std::vector<std::string> lines = log.lines();
  ASSERT_FALSE(lines.empty());
  size_t bytes = 0;
  for (const std::string& l : lines) {
    bytes += l.size();
    EXPECT_THAT(l, Not(HasSubstr("\n"))) << "a client string started a line of its own";
    EXPECT_LE(l.size(), 1024u);
  }
  EXPECT_LE(bytes, 10u * 1024u);  // Was 40 MB for ten such chunks.
}

}  // namespace
}  // namespace rmarl
