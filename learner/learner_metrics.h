// The learner's Prometheus metrics and the dashboard's JSON, both rendered from the same
// TrainingStatus that GetStatus answers (plus the learner's histograms), so the three views
// (rmarlctl status, /metrics, the dashboard) cannot disagree. No LibTorch.
#ifndef RMARL_LEARNER_LEARNER_METRICS_H_
#define RMARL_LEARNER_LEARNER_METRICS_H_

#include <cstdint>
#include <deque>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "obs/prometheus.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::learner {

// Histograms the learner observes as it runs. Thread-safe (obs::Histogram).
struct LearnerHistograms {
  obs::Histogram sample_seconds{obs::Histogram::Exponential(0.0005, 2, 14)};  // Sample RPC, a round.
  obs::Histogram weight_swap_seconds{obs::Histogram::Exponential(0.0001, 2, 16)};  // Publish -> swap.
};

// At most this many actors get their own labelled series; the rest are counted in
// rmarl_learner_actors and rmarl_learner_actors_live only (bounded cardinality).
inline constexpr int kMaxActorSeries = 64;

// The text exposition of `s` (filled as GetStatus fills it) and `h`.
std::string LearnerMetricsText(const v1::TrainingStatus& s, const LearnerHistograms& h);

// The dashboard's history: one point per Record (a thread of the learner calls it every 2 s),
// the newest `capacity` kept, each numbered from 1 in recording order. Thread-safe.
class StatusHistory {
 public:
  explicit StatusHistory(size_t capacity = 1800) : capacity_(capacity) {}
  void Record(const v1::TrainingStatus& s) ABSL_LOCKS_EXCLUDED(mu_);
  // {"status": <s in protobuf's JSON mapping>, "history": [{"n":1,"t":unix_s,"updates":..},
  // ...], "history_next": N}: the kept points numbered above `after` (all with 0), and the
  // number of the newest point recorded (0 before any). A page asks with after = the
  // history_next it last saw and appends, so each refresh carries only the new points.
  std::string Json(const v1::TrainingStatus& s, uint64_t after = 0) const
      ABSL_LOCKS_EXCLUDED(mu_);

 private:
  const size_t capacity_;
  mutable absl::Mutex mu_;
  uint64_t recorded_ ABSL_GUARDED_BY(mu_) = 0;
  std::deque<std::pair<uint64_t, std::string>> points_ ABSL_GUARDED_BY(mu_);  // n, JSON object.
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_LEARNER_METRICS_H_
