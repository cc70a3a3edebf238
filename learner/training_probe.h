// TrainingProbe: what a critic has learned, measured on fresh episodes (rmarl-train
// --diagnose_every; issue 40's diagnosis). Every probe plays `games` episodes of its own
// VectorEnv (seeded apart from training) with the current actors' exploring actions (its own
// noise generators), so training's random streams, and so the run, are the same with probes
// on or off. On those transitions, per agent i (Q = critic_i(x, a); Q' = target_critic_i at
// x' and the target actors' deterministic actions; R the true reward, r~ the noisy one):
//   q_mean              mean Q
//   td_true_mse         mean (Q - (R + gamma Q'))^2: the fit to the true reward's target
//   td_trained_mse      mean (Q - (r_t + gamma Q'))^2, r_t the reward the critic is trained on
//                       (r~; R for oracle_true_reward; the target nature's for R-MADDPG)
//   target_var          variance of r_t + gamma Q' over the transitions
//   overestimation      mean over steps t of Q_t - G_t, G_t the discounted true return from t
//                       to the episode's end plus gamma^(T-t) critic_i(x_T, actors(x_T)) (the
//                       critic's own value of the last next state: MPE bootstraps through the
//                       time limit, so Q estimates an unending return)
//   overestimation_t0   the same at each episode's first step
//   target_reward_r2    R^2 of r_t against R: 1 - sum (R - r_t)^2 / sum (R - mean R)^2
//   reward_model_r2     R^2 of the reward model Rhat_i against R (NaN without one)
//   policy_entropy      mean entropy (nats) of the actor's softmax, summed over its action's
//                       parts (NaN for continuous actions): how much it still explores
// A critic with several outputs (quantiles) counts as their mean; of twin critics, the first
// and its target are measured. Not thread-safe.
#ifndef RMARL_LEARNER_TRAINING_PROBE_H_
#define RMARL_LEARNER_TRAINING_PROBE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::envs {
class VectorEnv;
}

namespace rmarl::learner {

class MultiAgentDdpg;

struct ProbeStats {
  double q_mean = 0, td_true_mse = 0, td_trained_mse = 0, target_var = 0, overestimation = 0,
         overestimation_t0 = 0, target_reward_r2 = 0, reward_model_r2 = 0, policy_entropy = 0;
};

// G_t = rewards[t] + gamma G_{t+1} for t < T, G_T = tail.
std::vector<double> BootstrappedReturns(const std::vector<double>& rewards, double gamma,
                                        double tail);
// 1 - sum (truth - pred)^2 / sum (truth - mean truth)^2; NaN when truth is constant.
double RSquared(const std::vector<double>& truth, const std::vector<double>& pred);

// The diagnostics.csv columns: episodes, env_steps, updates, then per agent k the stats as
// "agent<k>_<name>".
std::vector<std::string> ProbeColumnNames(int num_agents);

class TrainingProbe {
 public:
  // InvalidArgument for games < 1 or an unknown scenario.
  static absl::StatusOr<std::unique_ptr<TrainingProbe>> Create(const v1::ExperimentConfig& config,
                                                               int games);
  ~TrainingProbe();

  // One probe: `games` fresh episodes, then every agent's stats. env_steps sets the
  // continuous actions' exploration sigma (the training schedule's at that step).
  absl::StatusOr<std::vector<ProbeStats>> Run(MultiAgentDdpg& algo, int64_t env_steps);

 private:
  TrainingProbe(v1::ExperimentConfig config, int games);
  struct Rng;
  v1::ExperimentConfig config_;
  int games_;
  uint64_t probes_ = 0;
  std::unique_ptr<envs::VectorEnv> vec_;
  std::unique_ptr<Rng> rng_;
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_TRAINING_PROBE_H_
