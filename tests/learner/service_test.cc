// The learner's serving side without a network: the weight board, the status board and the
// LearnerService handlers called directly.
#include "learner/learner_service.h"

#include <thread>

#include "config/config.h"
#include "gmock/gmock.h"
#include "grpcpp/server_context.h"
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

}  // namespace
}  // namespace rmarl::learner
