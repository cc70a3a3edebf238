// The learner's serving side without a network: the weight board, the status board and the
// LearnerService handlers called directly.
#include "learner/learner_service.h"

#include <cmath>
#include <thread>

#include "actor/episode_reporter.h"
#include "config/config.h"
#include "gmock/gmock.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "grpcpp/server_context.h"
#include "rpc/channel.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

std::shared_ptr<const v1::Weights> Version(uint64_t v) {
  auto w = std::make_shared<v1::Weights>();
  w->set_version(v);
  return w;
}

TEST(WeightBoardTest, WaitNewerReturnsOnlyNewerVersionsAndWakesOnPublishOrClose) {
  WeightBoard board;
  EXPECT_EQ(board.version(), 0u);
  EXPECT_EQ(board.WaitNewer(0, absl::Now()), nullptr);  // Nothing published yet.
  board.Publish(Version(3));
  EXPECT_EQ(board.WaitNewer(2, absl::Now())->version(), 3u);
  EXPECT_EQ(board.WaitNewer(3, absl::Now() + absl::Milliseconds(20)), nullptr);
  // A waiter wakes when a newer version is published.
  std::shared_ptr<const v1::Weights> got;
  std::thread waiter([&] { got = board.WaitNewer(3, absl::Now() + absl::Seconds(30)); });
  board.Publish(Version(5));
  waiter.join();
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(got->version(), 5u);
  // Close wakes a waiter with nothing new: it returns null long before its deadline.
  std::thread closed([&] { got = board.WaitNewer(5, absl::Now() + absl::Hours(1)); });
  board.Close();
  closed.join();
  EXPECT_EQ(got, nullptr);
}

v1::EpisodeReport Report(uint64_t actor, uint64_t incarnation, int episodes, double ret) {
  v1::EpisodeReport r;
  r.set_actor_id(actor);
  r.set_incarnation(incarnation);
  r.set_env_steps(100);
  r.set_policy_version(4);
  for (int e = 0; e < episodes; ++e) {
    v1::EpisodeSummary* s = r.add_episodes();
    s->add_true_return(ret);       // The adversary.
    s->add_noisy_return(ret + 1);
    s->add_true_return(-ret);      // The good agent.
    s->add_noisy_return(-ret - 1);
    (*s->mutable_metrics())["agent_on_target_steps"] = e;
  }
  r.add_weight_swap_latency_us(1000);
  r.add_weight_swap_latency_us(3000);
  return r;
}

TEST(LearnerServiceTest, ReportsAreValidatedCountedAndShownInTheStatus) {
  const v1::ExperimentConfig config = *ParseExperimentConfig("", {"env.scenario=simple_push"});
  WeightBoard weights;
  weights.Publish(Version(6));
  StatusBoard board(config, {true, false}, {"agent_on_target_steps"});
  LearnerServiceImpl service(&weights, &board, [](v1::TrainingStatus* s) {
    s->set_weights_version(6);
    s->set_updates(60);
  });
  grpc::ServerContext context;
  v1::EpisodeReportAck ack;
  const v1::EpisodeReport good = Report(7, 1, 3, 2.0);
  ASSERT_TRUE(service.ReportEpisodes(&context, &good, &ack).ok());
  EXPECT_EQ(ack.accepted(), 3);
  // A report whose episodes have the wrong agent count is refused, naming the field.
  v1::EpisodeReport bad = Report(7, 1, 1, 2.0);
  bad.mutable_episodes(0)->add_true_return(0.0);
  grpc::Status refused = service.ReportEpisodes(&context, &bad, &ack);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(refused.error_message(), ::testing::HasSubstr("episodes[0].true_return"));
  v1::EpisodeReport anonymous = Report(0, 1, 1, 2.0);
  EXPECT_EQ(service.ReportEpisodes(&context, &anonymous, &ack).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  v1::StatusRequest request;
  v1::TrainingStatus status;
  ASSERT_TRUE(service.GetStatus(&context, &request, &status).ok());
  EXPECT_EQ(status.updates(), 60u);
  ASSERT_EQ(status.actors_size(), 1);
  EXPECT_EQ(status.actors(0).actor_id(), 7u);
  EXPECT_TRUE(status.actors(0).alive());
  EXPECT_EQ(status.actors(0).episodes(), 3u);
  EXPECT_EQ(status.actors(0).policy_lag(), 2u);  // Learner at 6, actor at 4.
  EXPECT_EQ(status.live_actors(), 1);
  ASSERT_EQ(status.teams_size(), 2);
  for (const v1::TeamStatus& t : status.teams()) {
    EXPECT_EQ(t.episodes(), 3);
    EXPECT_DOUBLE_EQ(t.mean_true_return(), t.team() == "adversaries" ? 2.0 : -2.0);
  }
  EXPECT_DOUBLE_EQ(status.teams(0).metrics().at("agent_on_target_steps"), 1.0);  // (0+1+2)/3.
  EXPECT_EQ(status.weight_swaps(), 2);
  EXPECT_EQ(status.weight_swap_latency_p50_us(), 3000);
  // A new incarnation of the same actor id starts its counts again.
  const v1::EpisodeReport restarted = Report(7, 2, 1, 2.0);
  ASSERT_TRUE(service.ReportEpisodes(&context, &restarted, &ack).ok());
  v1::TrainingStatus again;
  ASSERT_TRUE(service.GetStatus(&context, &request, &again).ok());
  EXPECT_EQ(again.actors(0).episodes(), 1u);
}

TEST(StatusBoardLimitsTest, ReportsBeyondTheLimitsAreRefusedNamingThem) {
  const v1::ExperimentConfig config = *ParseExperimentConfig(
      "", {"env.scenario=simple_push", "limits.max_episodes_per_report=5"});
  StatusBoard board(config, {true, false}, {"agent_on_target_steps"});
  EXPECT_TRUE(board.Report(Report(1, 1, 5, 1.0)).ok());
  const absl::Status many = board.Report(Report(1, 1, 6, 1.0));
  EXPECT_EQ(many.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(many.message(), ::testing::HasSubstr("limits.max_episodes_per_report"));
  // Only the scenario's metric names: an unknown key (here with a terminal escape) is refused,
  // and the message shows it escaped.
  v1::EpisodeReport odd = Report(1, 1, 1, 1.0);
  (*odd.mutable_episodes(0)->mutable_metrics())["\x1b[2Jowned"] = 1.0;
  const absl::Status unknown = board.Report(odd);
  EXPECT_EQ(unknown.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(unknown.message(), ::testing::HasSubstr("is not a metric of this scenario"));
  EXPECT_THAT(std::string(unknown.message()), ::testing::Not(::testing::HasSubstr("\x1b")));
  v1::EpisodeReport nan = Report(1, 1, 1, std::nan(""));
  EXPECT_THAT(board.Report(nan).message(), ::testing::HasSubstr("not finite"));
  EXPECT_EQ(board.episodes(), 5u);  // Only the good report counted.
}

TEST(StatusBoardLimitsTest, TrackedActorsAreBoundedAndDeadOnesMakeRoom) {
  const v1::ExperimentConfig config = *ParseExperimentConfig(
      "", {"env.scenario=simple_push", "limits.max_tracked_actors=2",
           "learner.actor_timeout_s=1"});
  StatusBoard board(config, {true, false}, {"agent_on_target_steps"});
  ASSERT_TRUE(board.Report(Report(1, 1, 1, 1.0)).ok());
  ASSERT_TRUE(board.Report(Report(2, 1, 1, 1.0)).ok());
  const absl::Status full = board.Report(Report(3, 1, 1, 1.0));
  EXPECT_EQ(full.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(full.message(), ::testing::HasSubstr("limits.max_tracked_actors"));
  EXPECT_TRUE(board.Report(Report(2, 1, 1, 1.0)).ok());  // A known actor always reports.
  absl::SleepFor(absl::Milliseconds(1100));  // Both now dead (no sign of life for 1 s).
  board.SawActor(2);                         // Actor 2 is alive again; actor 1 is not.
  ASSERT_TRUE(board.Report(Report(3, 1, 1, 1.0)).ok());
  v1::TrainingStatus status;
  board.Fill(1, &status);
  std::vector<uint64_t> ids;
  for (const v1::ActorStatus& a : status.actors()) ids.push_back(a.actor_id());
  EXPECT_THAT(ids, ::testing::UnorderedElementsAre(2u, 3u));  // Actor 1 expired.
}

// `service` on a plaintext loopback port (written to *port); null if it did not start.
std::unique_ptr<grpc::Server> Serve(LearnerServiceImpl* service, int* port) {
  grpc::ServerBuilder builder;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), port);
  builder.RegisterService(service);
  return builder.BuildAndStart();
}

TEST(LearnerServiceTest, WatchWeightsStreamsAreBounded) {
  const v1::ExperimentConfig config = *ParseExperimentConfig("", {"env.scenario=simple_push"});
  WeightBoard weights;
  weights.Publish(Version(1));
  StatusBoard board(config, {true, false}, {"agent_on_target_steps"});
  LearnerServiceImpl service(&weights, &board, [](v1::TrainingStatus*) {}, /*max_watch_streams=*/1);
  int port = 0;
  std::unique_ptr<grpc::Server> server = Serve(&service, &port);
  ASSERT_NE(server, nullptr);
  auto stub = v1::LearnerService::NewStub(MakeChannel("127.0.0.1:" + std::to_string(port)));
  grpc::ClientContext first;
  v1::WatchRequest request;
  auto held = stub->WatchWeights(&first, request);
  v1::Weights w;
  ASSERT_TRUE(held->Read(&w));  // The first stream is open and holds its slot.
  grpc::ClientContext second;
  second.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  auto refused = stub->WatchWeights(&second, request);
  EXPECT_FALSE(refused->Read(&w));
  const grpc::Status s = refused->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(s.error_message(), ::testing::HasSubstr("limits.max_streams_per_method"));
  first.TryCancel();
  (void)held->Finish();
  weights.Close();
  server->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(1)));
}

// An actor whose games finish more episodes than one report holds: the reporter sends them
// in as many reports as it takes, and every one reaches the status board by the time the
// reporter is destroyed (an actor's exit), none dropped.
TEST(LearnerServiceTest, AReporterDeliversEveryEpisodeInReportsOfTheLimit) {
  const v1::ExperimentConfig config = *ParseExperimentConfig("", {"env.scenario=simple_push"});
  WeightBoard weights;
  StatusBoard board(config, {true, false}, {"agent_on_target_steps"});
  LearnerServiceImpl service(&weights, &board, [](v1::TrainingStatus*) {});
  int port = 0;
  std::unique_ptr<grpc::Server> server = Serve(&service, &port);
  ASSERT_NE(server, nullptr);
  {
    // Reports of at most 100 episodes, one interval (an hour) that never passes: only the
    // drain at the stop sends.
    actor::EpisodeReporter reporter("127.0.0.1:" + std::to_string(port), 7, 1, absl::Hours(1),
                                    /*max_pending=*/10'000, /*max_per_report=*/100);
    const v1::EpisodeReport one = Report(7, 1, 1, 2.0);
    for (int e = 0; e < 2'500; ++e) reporter.Add(one.episodes(0));
  }
  EXPECT_EQ(board.episodes(), 2'500u);
  weights.Close();
  server->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(1)));
}

}  // namespace
}  // namespace rmarl::learner
