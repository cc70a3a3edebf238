// The actor's weight subscriber against an in-process LearnerService on loopback: first
// weights, newer versions, a restarted learner, and one that restarted from an older version.
#include "actor/weight_subscriber.h"

#include "config/config.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "gtest/gtest.h"
#include "learner/learner_service.h"

namespace rmarl::actor {
namespace {

// A learner's serving side: a weight board behind LearnerService on loopback.
class FakeLearner {
 public:
  explicit FakeLearner(int port = 0)
      : board_(*ParseExperimentConfig("", {}), {false}, {}),
        service_(&weights_, &board_, [](v1::TrainingStatus*) {}) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:" + std::to_string(port),
                             grpc::InsecureServerCredentials(), &port_);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
  }
  ~FakeLearner() {
    weights_.Close();
    if (server_) server_->Shutdown(absl::ToChronoTime(absl::Now() + absl::Seconds(1)));
  }
  bool ok() const { return server_ != nullptr && port_ != 0; }
  int port() const { return port_; }
  void Publish(uint64_t version) {
    auto w = std::make_shared<v1::Weights>();
    w->set_version(version);
    weights_.Publish(std::move(w));
  }

 private:
  learner::WeightBoard weights_;
  learner::StatusBoard board_;
  learner::LearnerServiceImpl service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

std::string Address(int port) { return "127.0.0.1:" + std::to_string(port); }

// Polls (bounded: 30 s) until `done`.
template <typename F>
bool Eventually(F done) {
  for (int i = 0; i < 3000; ++i) {
    if (done()) return true;
    absl::SleepFor(absl::Milliseconds(10));
  }
  return done();
}

TEST(WeightSubscriberTest, TakesTheFirstWeightsThenEveryNewerVersion) {
  FakeLearner learner;
  ASSERT_TRUE(learner.ok());
  learner.Publish(1);
  WeightSubscriber sub(Address(learner.port()), 3);
  ASSERT_TRUE(sub.WaitForFirst(absl::Seconds(30)));
  EXPECT_EQ(sub.latest_version(), 1u);
  ASSERT_NE(sub.Newer(0), nullptr);
  EXPECT_EQ(sub.Newer(0)->version(), 1u);
  EXPECT_EQ(sub.Newer(1), nullptr);  // Only versions above the caller's.
  learner.Publish(2);
  ASSERT_TRUE(Eventually([&] { return sub.latest_version() == 2; }));
  EXPECT_TRUE(sub.connected());
}

TEST(WeightSubscriberTest, NoLearnerMeansNoWeightsAndWaitForFirstTimesOut) {
  int port = 0;
  {
    FakeLearner gone;
    ASSERT_TRUE(gone.ok());
    port = gone.port();
  }
  WeightSubscriber sub(Address(port), 3);
  EXPECT_FALSE(sub.WaitForFirst(absl::Milliseconds(100)));
  EXPECT_EQ(sub.latest_version(), 0u);
  EXPECT_EQ(sub.Newer(0), nullptr);
  EXPECT_FALSE(sub.connected());
}

TEST(WeightSubscriberTest, ReconnectsToARestartedLearnerAndNeverGoesBackwards) {
  auto learner = std::make_unique<FakeLearner>();
  ASSERT_TRUE(learner->ok());
  const int port = learner->port();
  learner->Publish(3);
  WeightSubscriber sub(Address(port), 3);
  ASSERT_TRUE(sub.WaitForFirst(absl::Seconds(30)));
  learner.reset();  // The learner goes away...
  ASSERT_TRUE(Eventually([&] { return !sub.connected(); }));
  // ...and comes back from an older checkpoint, at version 2: the subscriber keeps 3.
  learner = std::make_unique<FakeLearner>(port);
  ASSERT_TRUE(learner->ok()) << "port " << port << " could not be bound again";
  learner->Publish(2);
  ASSERT_TRUE(Eventually([&] { return sub.connected(); }));
  EXPECT_EQ(sub.latest_version(), 3u);
  EXPECT_EQ(sub.Newer(2)->version(), 3u);
  learner->Publish(4);  // A newer version reaches it on the new stream.
  ASSERT_TRUE(Eventually([&] { return sub.latest_version() == 4; }));
}

}  // namespace
}  // namespace rmarl::actor
