// TLS and per-role authorization (issue 14), over loopback with certificates made here: who may
// call what, what a wrong credential gets, handshake failures, expiry, rotation, and the
// plaintext-remote refusal.
#include "rpc/security.h"

#include <filesystem>
#include <thread>

#include "config/config.h"
#include "gmock/gmock.h"
#include "grpcpp/server_builder.h"
#include "gtest/gtest.h"
#include "learner/learner_service.h"
#include "replay/client.h"
#include "replay/server.h"
#include "rpc/channel.h"
#include "tests/replay/test_util.h"
#include "tests/rpc/test_certs.h"
#include "tests/testing/temp_dir.h"

namespace rmarl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::MakeCa;
using testing::MakeLeaf;
using testing::Pem;
using testing::WriteFile;

std::string MakeDir(const std::string& prefix) {
  const std::string dir = rmarl::testing::FreshTestDir(prefix);
  std::filesystem::create_directories(dir);
  return dir;
}

constexpr int kPermissionDenied = static_cast<int>(absl::StatusCode::kPermissionDenied);

std::string Secret(char c) { return std::string(40, c); }
using testing::TokenText;
using testing::TokensFile;

TEST(TokenTest, ParsesRoleNameAndSecret) {
  absl::StatusOr<Token> t = ParseToken(TokenText("actor", "actor-3", 'a'));
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->role, Role::kActor);
  EXPECT_EQ(t->name, "actor-3");
  for (const std::string& bad : std::vector<std::string>{"", "actor", "actor.x", "root.x." + Secret('a'), "actor..", "actor.x.short",
        "actor.x." + Secret('g'), "actor.a/b." + Secret('a'), "actor.x." + Secret('a') + ".y"}) {
    EXPECT_FALSE(ParseToken(bad).ok()) << bad;
  }
}

TEST(TokenTest, Sha256MatchesThePublishedVector) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

// Issue 32, item 3: a digest that could not be computed (empty) or is short matches nothing.
// Before, the comparison ran over the computed digest's length, so an empty one matched every
// entry of the tokens file.
TEST(TokenTest, OnlyFullEqualDigestsMatch) {
  const std::string a = Sha256Hex("actor.a." + Secret('a'));
  const std::string b = Sha256Hex("actor.b." + Secret('b'));
  ASSERT_EQ(a.size(), 64u);
  EXPECT_TRUE(SameTokenDigest(a, a));
  EXPECT_FALSE(SameTokenDigest(a, b));
  EXPECT_FALSE(SameTokenDigest(a, ""));
  EXPECT_FALSE(SameTokenDigest("", a));
  EXPECT_FALSE(SameTokenDigest("", ""));
  EXPECT_FALSE(SameTokenDigest(a.substr(0, 32), a.substr(0, 32)));  // Equal but short.
  EXPECT_FALSE(SameTokenDigest(a + "00", a + "00"));                // Equal but long.
}

TEST(LoopbackTest, KnowsLoopbackFromTheRest) {
  for (const char* a : {"127.0.0.1:1", "127.1.2.3:50051", "localhost:5", "[::1]:7", "unix:/tmp/s"}) {
    EXPECT_TRUE(IsLoopbackAddress(a)) << a;
  }
  for (const char* a : {"0.0.0.0:50051", "[::]:1", "10.0.0.1:1", "replay:50051", "127.0.0.1.evil:1",
                        "128.0.0.1:1", "127.0.0.256:1"}) {
    EXPECT_FALSE(IsLoopbackAddress(a)) << a;
  }
}

class AuthorizerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeDir("rmarl_auth_");
    v1::SecurityConfig c;
    c.set_tokens_file(TokensFile(dir_, {actor_, learner_, admin_}));
    auto a = Authorizer::Create(c);
    ASSERT_TRUE(a.ok()) << a.status();
    auth_ = *std::move(a);
  }
  absl::StatusCode Code(const std::string& token, RoleSet allowed) {
    return auth_->CheckCredentials("Bearer " + token, "", allowed, "Test").status().code();
  }
  std::string dir_;
  const std::string actor_ = TokenText("actor", "actor-1", 'a');
  const std::string learner_ = TokenText("learner", "learner", 'b');
  const std::string admin_ = TokenText("admin", "ops", 'c');
  std::unique_ptr<Authorizer> auth_;
};

TEST_F(AuthorizerTest, EachRoleMayCallOnlyItsMethods) {
  EXPECT_EQ(Code(actor_, Roles(Role::kActor)), absl::StatusCode::kOk);
  EXPECT_EQ(Code(actor_, Roles(Role::kLearner)), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code(learner_, Roles(Role::kLearner)), absl::StatusCode::kOk);
  EXPECT_EQ(Code(learner_, Roles(Role::kActor)), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Code(admin_, Roles(Role::kActor)), absl::StatusCode::kOk);  // Admin: everything.
  EXPECT_EQ(Code(admin_, Roles(Role::kAdmin)), absl::StatusCode::kOk);
  EXPECT_EQ(Code(actor_, Roles(Role::kAdmin)), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(auth_->permission_denied(), 3);
  EXPECT_EQ(auth_->unauthenticated(), 0);
}

TEST_F(AuthorizerTest, MissingOrUnknownOrTamperedTokensAreUnauthenticated) {
  EXPECT_EQ(auth_->CheckCredentials("", "", Roles(Role::kActor), "T").status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(auth_->CheckCredentials(actor_, "", Roles(Role::kActor), "T").status().code(),
            absl::StatusCode::kUnauthenticated);  // No "Bearer ".
  EXPECT_EQ(Code(TokenText("actor", "actor-1", 'd'), Roles(Role::kActor)),
            absl::StatusCode::kUnauthenticated);
  // A known secret under another role's name does not match any digest.
  EXPECT_EQ(Code(TokenText("admin", "actor-1", 'a'), Roles(Role::kActor)),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(auth_->unauthenticated(), 4);
}

TEST_F(AuthorizerTest, TheMessageNamesTheHolderButNeverTheToken) {
  absl::StatusOr<Caller> c = auth_->CheckCredentials("Bearer " + actor_, "", Roles(Role::kLearner),
                                                     "Sample");
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(), HasSubstr("actor-1"));
  EXPECT_THAT(c.status().message(), Not(HasSubstr(Secret('a'))));
}

// The HTTP port: under mutual TLS a request may come without a certificate (plaintext
// loopback, or HTTPS with optional client certificates); then the token alone decides.
TEST_F(AuthorizerTest, OptionalCertificateLetsTheTokenDecide) {
  v1::SecurityConfig config;
  config.set_tokens_file(TokensFile(dir_, {admin_, actor_}));
  config.set_tls_cert("unused.pem");
  config.set_tls_ca("unused-ca.pem");
  std::unique_ptr<Authorizer> mtls = *Authorizer::Create(config);
  // CheckCredentials insists on the certificate under mutual TLS...
  EXPECT_EQ(mtls->CheckCredentials("Bearer " + admin_, "", Roles(Role::kAdmin), "/metrics")
                .status().code(), absl::StatusCode::kUnauthenticated);
  // ...CheckOptionalCertificate takes the token when there is none.
  EXPECT_TRUE(mtls->CheckOptionalCertificate("Bearer " + admin_, "", Roles(Role::kAdmin),
                                             "/metrics").ok());
  EXPECT_EQ(mtls->CheckOptionalCertificate("Bearer " + actor_, "", Roles(Role::kAdmin),
                                           "/metrics").status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(mtls->CheckOptionalCertificate("", "", Roles(Role::kAdmin), "/metrics").status().code(),
            absl::StatusCode::kUnauthenticated);
  // A presented certificate still counts, and must agree with the token.
  EXPECT_EQ(mtls->CheckOptionalCertificate("Bearer " + admin_, "actor", Roles(Role::kAdmin),
                                           "/metrics").status().code(),
            absl::StatusCode::kPermissionDenied);
  // Mutual TLS without tokens: nothing can stand in for the certificate.
  v1::SecurityConfig certs_only;
  certs_only.set_tls_cert("unused.pem");
  certs_only.set_tls_ca("unused-ca.pem");
  std::unique_ptr<Authorizer> only = *Authorizer::Create(certs_only);
  EXPECT_EQ(only->CheckOptionalCertificate("", "", Roles(Role::kAdmin), "/metrics").status().code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_TRUE(only->CheckOptionalCertificate("", "admin", Roles(Role::kAdmin), "/metrics").ok());
}

TEST_F(AuthorizerTest, AnActorMayUseOnlyTheIdOfItsName) {
  absl::StatusOr<Caller> c =
      auth_->CheckCredentials("Bearer " + actor_, "", Roles(Role::kActor), "Insert");
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(auth_->CheckActorId(*c, ActorIdForName("actor-1")).ok());
  EXPECT_EQ(auth_->CheckActorId(*c, ActorIdForName("actor-2")).code(),
            absl::StatusCode::kPermissionDenied);
  // A shared actor token ("actor.actor.secret") proves the role only: any id.
  const std::string shared = TokenText("actor", "actor", 'f');
  v1::SecurityConfig config;
  config.set_tokens_file(TokensFile(dir_, {shared}));
  std::unique_ptr<Authorizer> with_shared = *Authorizer::Create(config);
  absl::StatusOr<Caller> replica =
      with_shared->CheckCredentials("Bearer " + shared, "", Roles(Role::kActor), "Insert");
  ASSERT_TRUE(replica.ok());
  EXPECT_FALSE(replica->bound);
  EXPECT_TRUE(with_shared->CheckActorId(*replica, 12345).ok());
  // Admin and learner callers are not actors: no binding.
  absl::StatusOr<Caller> admin =
      auth_->CheckCredentials("Bearer " + admin_, "", Roles(Role::kActor), "Insert");
  EXPECT_TRUE(auth_->CheckActorId(*admin, 12345).ok());
}

TEST(AuthorizerFileTest, BadTokensFilesNameTheFieldAndLine) {
  const std::string dir = MakeDir("rmarl_auth_file_");
  v1::SecurityConfig c;
  c.set_tokens_file(dir + "/missing");
  EXPECT_THAT(Authorizer::Create(c).status().message(), HasSubstr("security.tokens_file"));
  for (const std::string& text :
       {std::string("actor a1\n"), "boss a1 " + std::string(64, 'a') + "\n",
        "actor a1 " + std::string(63, 'a') + "\n",
        "actor a1 " + std::string(64, 'a') + "\nactor a1 " + std::string(64, 'b') + "\n",
        std::string("# only comments\n")}) {
    WriteFile(dir + "/t", text);
    c.set_tokens_file(dir + "/t");
    absl::StatusOr<std::unique_ptr<Authorizer>> a = Authorizer::Create(c);
    ASSERT_FALSE(a.ok()) << text;
    EXPECT_THAT(a.status().message(), HasSubstr("security.tokens_file")) << text;
  }
}

TEST(ClientSecurityTest, BadFilesNameTheField) {
  const std::string dir = MakeDir("rmarl_client_sec_");
  v1::SecurityConfig c;
  c.set_token_file(dir + "/none");
  EXPECT_THAT(ClientSecurityFrom(c).status().message(), HasSubstr("security.token_file"));
  WriteFile(dir + "/tok", "not a token\n");
  c.set_token_file(dir + "/tok");
  EXPECT_THAT(ClientSecurityFrom(c).status().message(), HasSubstr("security.token_file"));
  WriteFile(dir + "/tok", TokenText("actor", "a", 'e') + "\n");
  ASSERT_TRUE(ClientSecurityFrom(c).ok());
  c.set_tls_ca(dir + "/tok");  // Not PEM.
  EXPECT_THAT(ClientSecurityFrom(c).status().message(), HasSubstr("security.tls_ca"));
  c.clear_tls_ca();
  c.set_tls_cert(dir + "/tok");
  EXPECT_THAT(ClientSecurityFrom(c).status().message(), HasSubstr("security.tls_key"));
}

TEST(ServerCredentialsTest, PlaintextOffLoopbackIsRefusedUnlessAllowed) {
  const std::string dir = MakeDir("rmarl_plain_remote_");
  v1::SecurityConfig c;
  c.set_tokens_file(TokensFile(dir, {TokenText("admin", "ops", 'c')}));
  EXPECT_TRUE(ServerCredentialsFor(c, "127.0.0.1:0").ok());
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> s = ServerCredentialsFor(c, "0.0.0.0:0");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.status().message(), HasSubstr("--allow_insecure_remote"));
  c.set_allow_insecure_remote(true);
  EXPECT_TRUE(ServerCredentialsFor(c, "0.0.0.0:0").ok());
}

TEST(ServerCredentialsTest, TheReplayServerRefusesAPlaintextRemoteListen) {
  replay::ReplayServerOptions options;
  options.config = *ParseExperimentConfig("", {"replay.checkpoint_interval_s=0"});
  options.listen = "0.0.0.0:0";
  options.checkpoint_dir = MakeDir("rmarl_remote_");
  absl::StatusOr<std::unique_ptr<replay::ReplayServer>> s = replay::ReplayServer::Start(options);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("no caller is authenticated"));
}

// A replay server with the given security fields, and clients with their own.
class SecureReplayTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = MakeDir("rmarl_secure_replay_"); }

  std::string Put(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    WriteFile(path, text);
    return path;
  }
  void PutPair(const std::string& name, const Pem& pem) {
    Put(name + ".pem", pem.cert);
    Put(name + ".key", pem.key);
  }

  absl::Status Start(v1::SecurityConfig security) {
    replay::ReplayServerOptions options;
    options.config = *ParseExperimentConfig(
        "", {"replay.checkpoint_interval_s=0", "replay.capacity=10000",
             "actors.chunk_transitions=10", "replay.max_chunk_transitions=100",
             "replay.rate_limiter.min_size_to_sample=10", "replay.rate_limiter.error_buffer=1e9",
             "algorithm.batch_size=10", "algorithm.learning_starts=10"});
    *options.config.mutable_security() = std::move(security);
    options.listen = "127.0.0.1:0";
    options.checkpoint_dir = dir_ + "/ckpt";
    absl::StatusOr<std::unique_ptr<replay::ReplayServer>> s = replay::ReplayServer::Start(options);
    if (!s.ok()) return s.status();
    server_ = *std::move(s);
    return absl::OkStatus();
  }

  // A client of the server with these security fields.
  std::unique_ptr<replay::ReplayClient> Client(const v1::SecurityConfig& security) {
    absl::StatusOr<ClientSecurity> cs = ClientSecurityFrom(security);
    EXPECT_TRUE(cs.ok()) << cs.status();
    RpcOptions rpc;
    rpc.security = *cs;
    return std::make_unique<replay::ReplayClient>(
        "127.0.0.1:" + std::to_string(server_->port()), rpc);
  }
  v1::SecurityConfig WithToken(const std::string& token) {
    v1::SecurityConfig c;
    c.set_token_file(Put("token-" + std::to_string(++files_), token));
    return c;
  }

  // One chunk written under `actor_id`; the ack's status code.
  int InsertAs(replay::ReplayClient& client, uint64_t actor_id) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(20)));
    auto stream = client.stub().Insert(&context);
    v1::InsertRequest request;
    *request.mutable_chunk() =
        replay::testing::MakeChunk(replay::testing::SchemaFor("simple_spread"), actor_id, 0, 10, 0.f);
    v1::InsertAck ack;
    // A refused stream may end before the write (then Finish has the status).
    const bool got = stream->Write(request) && stream->Read(&ack);
    stream->WritesDone();
    const grpc::Status finish = stream->Finish();
    return got ? ack.status().code() : 1000 + finish.error_code();
  }

  std::string dir_;
  int files_ = 0;
  std::unique_ptr<replay::ReplayServer> server_;
};

TEST_F(SecureReplayTest, TokensOnLoopbackGateEveryMethodByRole) {
  const std::string actor = TokenText("actor", "actor-7", 'a');
  const std::string learner = TokenText("learner", "learner", 'b');
  const std::string admin = TokenText("admin", "ops", 'c');
  v1::SecurityConfig server;
  server.set_tokens_file(TokensFile(dir_, {actor, learner, admin}));
  ASSERT_TRUE(Start(server).ok());

  auto anonymous = Client(v1::SecurityConfig());
  absl::StatusOr<v1::ReplayInfo> info = anonymous->Info(absl::Seconds(10));
  EXPECT_EQ(info.status().code(), absl::StatusCode::kUnauthenticated);

  auto as_actor = Client(WithToken(actor));
  info = as_actor->Info(absl::Seconds(10));
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->schema().scenario(), "simple_spread");  // The schema, and nothing else.
  EXPECT_EQ(info->size(), 0);
  EXPECT_EQ(info->actors_size(), 0);
  EXPECT_FALSE(info->has_last_checkpoint());
  EXPECT_EQ(as_actor->Checkpoint(absl::Seconds(10)).status().code(),
            absl::StatusCode::kPermissionDenied);
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
  v1::SampleRequest sample;
  sample.set_batch_size(1);
  sample.set_num_batches(1);
  auto reader = as_actor->stub().Sample(&context, sample);
  v1::SampleBatch batch;
  EXPECT_FALSE(reader->Read(&batch));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::PERMISSION_DENIED);

  auto as_learner = Client(WithToken(learner));
  EXPECT_TRUE(as_learner->Info(absl::Seconds(10)).ok());
  EXPECT_EQ(as_learner->Checkpoint(absl::Seconds(10)).status().code(),
            absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(InsertAs(*as_learner, ActorIdForName("learner")), 1000 + grpc::PERMISSION_DENIED);

  auto as_admin = Client(WithToken(admin));
  EXPECT_TRUE(as_admin->Checkpoint(absl::Seconds(30)).ok());
  info = as_admin->Info(absl::Seconds(10));
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->unauthenticated_calls(), 1);
  EXPECT_EQ(info->permission_denied_calls(), 4);
}

TEST_F(SecureReplayTest, AnActorCannotInsertUnderAnotherActorsId) {
  const std::string actor = TokenText("actor", "actor-1", 'a');
  v1::SecurityConfig server;
  server.set_tokens_file(TokensFile(dir_, {actor, TokenText("actor", "actor-2", 'b')}));
  ASSERT_TRUE(Start(server).ok());
  auto client = Client(WithToken(actor));
  EXPECT_EQ(InsertAs(*client, ActorIdForName("actor-2")), kPermissionDenied);
  EXPECT_EQ(InsertAs(*client, ActorIdForName("actor-1")), 0);
  EXPECT_EQ(server_->table().size(), 10);
}

// Mutual TLS: the CA, a server certificate for loopback, client certificates per role.
class MutualTlsTest : public SecureReplayTest {
 protected:
  void SetUp() override {
    SecureReplayTest::SetUp();
    ca_ = MakeCa("rmarl test CA");
    Put("ca.pem", ca_.cert);
    PutPair("replay", MakeLeaf(ca_, "replay"));
    PutPair("learner", MakeLeaf(ca_, "learner"));
    PutPair("actor-1", MakeLeaf(ca_, "actor-1"));
  }
  v1::SecurityConfig ServerTls() {
    v1::SecurityConfig c;
    c.set_tls_cert(dir_ + "/replay.pem");
    c.set_tls_key(dir_ + "/replay.key");
    c.set_tls_ca(dir_ + "/ca.pem");
    c.set_reload_interval_s(1);
    return c;
  }
  v1::SecurityConfig ClientTls(const std::string& name, const std::string& ca = "ca.pem") {
    v1::SecurityConfig c;
    c.set_tls_ca(dir_ + "/" + ca);
    if (!name.empty()) {
      c.set_tls_cert(dir_ + "/" + name + ".pem");
      c.set_tls_key(dir_ + "/" + name + ".key");
    }
    return c;
  }
  Pem ca_;
};

TEST_F(MutualTlsTest, TheCertificateNamesTheRole) {
  ASSERT_TRUE(Start(ServerTls()).ok());
  EXPECT_TRUE(Client(ClientTls("learner"))->Info(absl::Seconds(10)).ok());
  auto actor = Client(ClientTls("actor-1"));
  EXPECT_EQ(actor->Checkpoint(absl::Seconds(10)).status().code(),
            absl::StatusCode::kPermissionDenied);
  // "actor-1" is a name of its own: its id is bound to it.
  EXPECT_EQ(InsertAs(*actor, ActorIdForName("actor-2")), kPermissionDenied);
  EXPECT_EQ(InsertAs(*actor, ActorIdForName("actor-1")), 0);
}

TEST_F(MutualTlsTest, AClientWithoutACertificateOrFromAnotherCaFailsTheHandshake) {
  ASSERT_TRUE(Start(ServerTls()).ok());
  const Pem other_ca = MakeCa("another CA");
  PutPair("stranger", MakeLeaf(other_ca, "admin"));
  absl::StatusOr<v1::ReplayInfo> info = Client(ClientTls("stranger"))->Info(absl::Seconds(5));
  EXPECT_EQ(info.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(info.status().message(), HasSubstr("refused this client's certificate"));
  info = Client(ClientTls(""))->Info(absl::Seconds(5));  // TLS, no client certificate.
  EXPECT_EQ(info.status().code(), absl::StatusCode::kUnavailable);
}

TEST_F(MutualTlsTest, PlaintextAndTlsDoNotMeet) {
  ASSERT_TRUE(Start(ServerTls()).ok());
  absl::StatusOr<v1::ReplayInfo> info = Client(v1::SecurityConfig())->Info(absl::Seconds(5));
  EXPECT_EQ(info.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(info.status().message(), HasSubstr("if it uses TLS, give --tls_ca"));
  server_.reset();
  ASSERT_TRUE(Start(v1::SecurityConfig()).ok());  // Plaintext server, TLS client.
  info = Client(ClientTls("learner"))->Info(absl::Seconds(5));
  EXPECT_EQ(info.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(info.status().message(), HasSubstr("the server answers in plaintext"));
}

TEST_F(MutualTlsTest, ExpiredCertificatesAreRefused) {
  PutPair("old-learner", MakeLeaf(ca_, "learner", {"localhost"}, {"127.0.0.1"}, -7200, -3600));
  ASSERT_TRUE(Start(ServerTls()).ok());
  EXPECT_EQ(Client(ClientTls("old-learner"))->Info(absl::Seconds(5)).status().code(),
            absl::StatusCode::kUnavailable);
  // And an expired server certificate, from the client's side.
  server_.reset();
  PutPair("replay", MakeLeaf(ca_, "replay", {"localhost"}, {"127.0.0.1"}, -7200, -3600));
  ASSERT_TRUE(Start(ServerTls()).ok());
  EXPECT_EQ(Client(ClientTls("learner"))->Info(absl::Seconds(5)).status().code(),
            absl::StatusCode::kUnavailable);
}

TEST_F(MutualTlsTest, ARotatedServerCertificateIsPickedUpWithoutARestart) {
  // The server starts with a certificate of an old CA; clients trust only the new one.
  const Pem old_ca = MakeCa("old CA");
  PutPair("replay", MakeLeaf(old_ca, "replay"));
  ASSERT_TRUE(Start(ServerTls()).ok());
  EXPECT_FALSE(Client(ClientTls("learner"))->Info(absl::Seconds(5)).ok());
  PutPair("replay", MakeLeaf(ca_, "replay"));  // Rotation on disk.
  bool served = false;
  for (int i = 0; i < 40 && !served; ++i) {  // Reloaded every second; 20 s at most.
    served = Client(ClientTls("learner"))->Info(absl::Seconds(2)).ok();
    if (!served) absl::SleepFor(absl::Milliseconds(500));
  }
  EXPECT_TRUE(served);
}

// The learner's service behind tokens: an actor may report only as itself, and status is
// for admin.
TEST(SecureLearnerTest, ActorsReportAsThemselvesAndStatusIsForAdmin) {
  const std::string dir = MakeDir("rmarl_secure_learner_");
  const std::string actor = TokenText("actor", "actor-1", 'a');
  const std::string admin = TokenText("admin", "ops", 'c');
  v1::SecurityConfig server_security;
  server_security.set_tokens_file(TokensFile(dir, {actor, admin}));
  absl::StatusOr<std::unique_ptr<Authorizer>> auth = Authorizer::Create(server_security);
  ASSERT_TRUE(auth.ok());
  const v1::ExperimentConfig config = *ParseExperimentConfig("", {});
  learner::WeightBoard weights;
  learner::StatusBoard board(config, {false, false, false}, {});
  learner::LearnerServiceImpl service(&weights, &board, [](v1::TrainingStatus*) {}, 4,
                                      auth->get());
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  ASSERT_NE(server, nullptr);
  auto stub_as = [&](const std::string& token) {
    RpcOptions rpc;
    WriteFile(dir + "/tok", token);
    v1::SecurityConfig c;
    c.set_token_file(dir + "/tok");
    rpc.security = *ClientSecurityFrom(c);
    return v1::LearnerService::NewStub(MakeChannel("127.0.0.1:" + std::to_string(port), rpc));
  };
  auto call_status = [](v1::LearnerService::Stub& stub) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
    v1::TrainingStatus status;
    return stub.GetStatus(&context, v1::StatusRequest(), &status);
  };
  auto report = [](v1::LearnerService::Stub& stub, uint64_t actor_id) {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(10)));
    v1::EpisodeReport r;
    r.set_actor_id(actor_id);
    v1::EpisodeReportAck ack;
    return stub.ReportEpisodes(&context, r, &ack);
  };
  auto as_actor = stub_as(actor);
  EXPECT_EQ(call_status(*as_actor).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(report(*as_actor, ActorIdForName("actor-2")).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(report(*as_actor, ActorIdForName("actor-1")).ok());
  auto as_admin = stub_as(admin);
  EXPECT_TRUE(call_status(*as_admin).ok());
  auto anonymous = v1::LearnerService::NewStub(MakeChannel("127.0.0.1:" + std::to_string(port)));
  EXPECT_EQ(call_status(*anonymous).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ((*auth)->permission_denied(), 2);
  EXPECT_EQ((*auth)->unauthenticated(), 1);
  server->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(1)));
}

}  // namespace
}  // namespace rmarl
