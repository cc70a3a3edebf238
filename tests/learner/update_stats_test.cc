// LossWindow: per-agent means over the last `capacity` updates, non-finite updates left out;
// and the losses as Prometheus gauges.
#include "learner/update_stats.h"

#include <cmath>
#include <limits>
#include <string>

#include "gtest/gtest.h"
#include "learner/learner_metrics.h"

namespace rmarl::learner {
namespace {

UpdateStats Stats(double critic0, double critic1) {
  UpdateStats s;
  s.critic_loss = {critic0, critic1};
  s.actor_loss = {-critic0, -critic1};
  s.q_mean = {2 * critic0, 2 * critic1};
  s.nature_loss = {0.0, critic1 / 4};
  return s;
}

TEST(LossWindow, NothingBeforeTheFirstUpdate) {
  LossWindow w(2);
  google::protobuf::RepeatedPtrField<v1::AgentLosses> out;
  w.Fill(&out);
  EXPECT_EQ(out.size(), 0);
}

TEST(LossWindow, MeansOverTheLastCapacityUpdates) {
  LossWindow w(2, /*capacity=*/3);
  w.Add(Stats(100, 100));  // Falls out of the window below.
  w.Add(Stats(1, 4));
  w.Add(Stats(2, 8));
  w.Add(Stats(3, 12));
  google::protobuf::RepeatedPtrField<v1::AgentLosses> out;
  w.Fill(&out);
  ASSERT_EQ(out.size(), 2);
  EXPECT_EQ(out[0].agent(), 0);
  EXPECT_DOUBLE_EQ(out[0].critic_loss(), 2.0);
  EXPECT_DOUBLE_EQ(out[0].actor_loss(), -2.0);
  EXPECT_DOUBLE_EQ(out[0].q_mean(), 4.0);
  EXPECT_DOUBLE_EQ(out[0].nature_loss(), 0.0);
  EXPECT_EQ(out[0].updates(), 3);
  EXPECT_EQ(out[1].agent(), 1);
  EXPECT_DOUBLE_EQ(out[1].critic_loss(), 8.0);
  EXPECT_DOUBLE_EQ(out[1].nature_loss(), 2.0);
}

TEST(LossWindow, LeavesOutNonFiniteAndMisshapenUpdates) {
  LossWindow w(2);
  w.Add(Stats(1, 1));
  w.Add(Stats(std::numeric_limits<double>::quiet_NaN(), 1));
  w.Add(Stats(1, std::numeric_limits<double>::infinity()));
  UpdateStats short_one = Stats(50, 50);
  short_one.q_mean.pop_back();
  w.Add(short_one);
  google::protobuf::RepeatedPtrField<v1::AgentLosses> out;
  w.Fill(&out);
  ASSERT_EQ(out.size(), 2);
  EXPECT_EQ(out[0].updates(), 1);
  EXPECT_DOUBLE_EQ(out[1].critic_loss(), 1.0);
}

TEST(LossWindow, AsPrometheusGaugesPerAgent) {
  LossWindow w(2);
  w.Add(Stats(0.5, 1.5));
  v1::TrainingStatus s;
  w.Fill(s.mutable_losses());
  LearnerHistograms h;
  const std::string text = LearnerMetricsText(s, h);
  EXPECT_NE(text.find("# TYPE rmarl_agent_critic_loss gauge"), std::string::npos) << text;
  EXPECT_NE(text.find("rmarl_agent_critic_loss{agent=\"0\"} 0.5\n"), std::string::npos) << text;
  EXPECT_NE(text.find("rmarl_agent_critic_loss{agent=\"1\"} 1.5\n"), std::string::npos) << text;
  EXPECT_NE(text.find("rmarl_agent_actor_loss{agent=\"1\"} -1.5\n"), std::string::npos) << text;
  EXPECT_NE(text.find("rmarl_agent_q_mean{agent=\"0\"} 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("rmarl_agent_nature_loss{agent=\"1\"} 0.375\n"), std::string::npos) << text;
}

}  // namespace
}  // namespace rmarl::learner
