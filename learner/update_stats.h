// UpdateStats: what one update round measured, per agent; LossWindow: their means over the
// recent updates, for the status RPC, /metrics, the dashboard and metrics.csv. No LibTorch.
#ifndef RMARL_LEARNER_UPDATE_STATS_H_
#define RMARL_LEARNER_UPDATE_STATS_H_

#include <deque>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "rmarl/v1/learner.pb.h"

namespace rmarl::learner {

struct UpdateStats {
  std::vector<double> critic_loss;  // Per agent.
  std::vector<double> actor_loss;   // Including the logits regularizer.
  std::vector<double> q_mean;       // Mean Q(x, a) over the batch before the critic step.
  std::vector<double> nature_loss;  // R-MADDPG agents' adversarial-head loss (0 for others).
};

// Means of each agent's statistics over the last `capacity` updates. Add and Fill may be called
// from different threads. Updates with a non-finite statistic are not added (the divergence
// guard counts them instead), so the means stay finite.
class LossWindow {
 public:
  static constexpr int kDefaultCapacity = 100;

  explicit LossWindow(int num_agents, int capacity = kDefaultCapacity);

  // Ignores stats whose vectors are not num_agents long or hold a non-finite value.
  void Add(const UpdateStats& stats);

  // One AgentLosses per agent, in agent order; none while no update was added.
  void Fill(google::protobuf::RepeatedPtrField<v1::AgentLosses>* out) const;

  int num_agents() const { return num_agents_; }

 private:
  const int num_agents_;
  const int capacity_;
  mutable absl::Mutex mu_;
  std::deque<UpdateStats> window_ ABSL_GUARDED_BY(mu_);
};

// The metrics.csv columns of the losses, four per agent ("agent0_critic_loss", ...), and one
// row's values from a status's losses (NaN where an agent has none yet).
std::vector<std::string> LossColumnNames(int num_agents);
std::vector<double> LossColumnValues(
    const google::protobuf::RepeatedPtrField<v1::AgentLosses>& losses, int num_agents);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_UPDATE_STATS_H_
