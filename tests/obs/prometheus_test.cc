#include "obs/prometheus.h"

#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "gtest/gtest.h"

namespace rmarl::obs {
namespace {

TEST(Exposition, GroupsFamiliesWithHelpAndTypeOnce) {
  Exposition e;
  e.Counter("rmarl_updates_total", "Updates so far", 42);
  e.Gauge("rmarl_actor_lag", "Versions behind", 3, {{"actor", "7"}});
  e.Gauge("rmarl_actor_lag", "Versions behind", 0, {{"actor", "9"}});
  EXPECT_EQ(e.Text(),
            "# HELP rmarl_updates_total Updates so far\n"
            "# TYPE rmarl_updates_total counter\n"
            "rmarl_updates_total 42\n"
            "# HELP rmarl_actor_lag Versions behind\n"
            "# TYPE rmarl_actor_lag gauge\n"
            "rmarl_actor_lag{actor=\"7\"} 3\n"
            "rmarl_actor_lag{actor=\"9\"} 0\n");
}

TEST(Exposition, EscapesLabelsAndHelpAndFormatsSpecialValues) {
  Exposition e;
  e.Gauge("g", "line one\nback\\slash", std::nan(""), {{"path", "a\"b\\c\nd"}});
  e.Gauge("h", "x", std::numeric_limits<double>::infinity());
  e.Gauge("i", "x", -std::numeric_limits<double>::infinity());
  e.Gauge("j", "x", 0.25);
  EXPECT_EQ(e.Text(),
            "# HELP g line one\\nback\\\\slash\n# TYPE g gauge\n"
            "g{path=\"a\\\"b\\\\c\\nd\"} NaN\n"
            "# HELP h x\n# TYPE h gauge\nh +Inf\n"
            "# HELP i x\n# TYPE i gauge\ni -Inf\n"
            "# HELP j x\n# TYPE j gauge\nj 0.25\n");
}

TEST(Exposition, SanitizesNames) {
  EXPECT_EQ(SanitizeName("agent-success.rate"), "agent_success_rate");
  EXPECT_EQ(SanitizeName("9lives"), "_lives");
  EXPECT_EQ(SanitizeName(""), "_");
}

TEST(Histogram, CumulativeBucketsSumAndCount) {
  Histogram h({1, 2, 4});
  for (double v : {0.5, 1.0, 1.5, 8.0, 3.0}) h.Observe(v);
  const Histogram::Snapshot s = h.snapshot();
  EXPECT_EQ(s.cumulative, (std::vector<uint64_t>{2, 3, 4, 5}));  // le is inclusive.
  EXPECT_EQ(s.count, 5u);
  EXPECT_EQ(s.sum, 14.0);
  Exposition e;
  e.Hist("rmarl_sample_seconds", "Sample latency", s, {{"table", "t"}});
  EXPECT_EQ(e.Text(),
            "# HELP rmarl_sample_seconds Sample latency\n"
            "# TYPE rmarl_sample_seconds histogram\n"
            "rmarl_sample_seconds_bucket{table=\"t\",le=\"1\"} 2\n"
            "rmarl_sample_seconds_bucket{table=\"t\",le=\"2\"} 3\n"
            "rmarl_sample_seconds_bucket{table=\"t\",le=\"4\"} 4\n"
            "rmarl_sample_seconds_bucket{table=\"t\",le=\"+Inf\"} 5\n"
            "rmarl_sample_seconds_sum{table=\"t\"} 14\n"
            "rmarl_sample_seconds_count{table=\"t\"} 5\n");
  EXPECT_EQ(FormatValue(0.1), "0.1");
  EXPECT_EQ(FormatValue(1.0 / 3), "0.33333333333333331");  // Needs all 17 digits.
}

TEST(Histogram, ConcurrentObservationsAllCount) {
  Histogram h(Histogram::Exponential(1, 2, 10));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      for (int i = 0; i < 10000; ++i) h.Observe(i % 2000);
    });
  for (auto& t : threads) t.join();
  const Histogram::Snapshot s = h.snapshot();
  EXPECT_EQ(s.count, 40000u);
  double want = 0;
  for (int i = 0; i < 10000; ++i) want += i % 2000;
  EXPECT_DOUBLE_EQ(s.sum, 4 * want);
}

}  // namespace
}  // namespace rmarl::obs
