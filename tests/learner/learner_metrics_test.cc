// StatusHistory: numbered points, the newest `capacity` kept, and `after` for incremental
// refreshes of the dashboard.
#include "learner/learner_metrics.h"

#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace rmarl::learner {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

v1::TrainingStatus WithUpdates(uint64_t updates) {
  v1::TrainingStatus s;
  s.set_updates(updates);
  return s;
}

TEST(StatusHistory, EmptyBeforeTheFirstPoint) {
  StatusHistory h;
  const std::string j = h.Json(WithUpdates(0));
  EXPECT_THAT(j, HasSubstr("\"history\":[],\"history_next\":0}"));
  EXPECT_THAT(j, HasSubstr("{\"status\":{"));
}

TEST(StatusHistory, AfterGivesOnlyTheNewerPoints) {
  StatusHistory h(/*capacity=*/3);
  for (uint64_t u = 10; u <= 50; u += 10) h.Record(WithUpdates(u));  // n = 1..5; 3..5 kept.
  const std::string all = h.Json(WithUpdates(50));
  EXPECT_THAT(all, Not(HasSubstr("\"n\":2,")));
  EXPECT_THAT(all, HasSubstr("{\"n\":3,"));
  EXPECT_THAT(all, HasSubstr("\"updates\":30,"));
  EXPECT_THAT(all, HasSubstr("{\"n\":5,"));
  EXPECT_THAT(all, HasSubstr("\"history_next\":5}"));
  const std::string newer = h.Json(WithUpdates(50), /*after=*/4);
  EXPECT_THAT(newer, Not(HasSubstr("{\"n\":4,")));
  EXPECT_THAT(newer, HasSubstr("\"history\":[{\"n\":5,"));
  EXPECT_THAT(h.Json(WithUpdates(50), 5), HasSubstr("\"history\":[],\"history_next\":5}"));
  // A page that saw more than this learner recorded (it restarted) gets no point and a
  // history_next below its own, its cue to start over.
  EXPECT_THAT(h.Json(WithUpdates(50), 99), HasSubstr("\"history\":[],\"history_next\":5}"));
}

}  // namespace
}  // namespace rmarl::learner
