// MultiAgentDdpg: MADDPG exactly as openai/maddpg (commit 3ceefa0) updates it, plus M3DDPG's
// and R-MADDPG's rules for the agents that use them.
//
// Per update round, for each agent i in index order: critic target with the target actors'
// Gumbel-softmax next actions and the target critic; one Adam step on the critic (gradients
// clipped per tensor); the actor loss -mean Q_i(x, a_1..ã_i..a_N) + actor_reg * mean(z_i^2)
// with ã_i a fresh Gumbel sample of the agent's own logits and the other actions from the
// replay batch, against the critic just updated; one Adam step on the actor; then soft
// updates of the target actor and target critic. Agent j > i therefore sees agent i's target
// actor already moved in this round, as in the reference.
//
// With parallel_agents the agents' steps of a round run concurrently (AgentPool) in Jacobi
// order: every agent's critic target and nature use the target networks as they were at the
// start of the round, and all soft updates are applied after every agent's step. Each agent
// then draws its Gumbel noise from its own generator (agent 0 from the sequential one), so a
// round's result does not depend on the number of threads, and one agent's round is the
// sequential round bit for bit. Not thread-safe: one caller at a time.
//
// The reward-noise remedies change the shared steps for every rule (rules/td3.cc,
// rules/quantile.cc): twin critics (the target takes min(Q1', Q2'), both critics step, the
// actor climbs Q1), target-policy smoothing (clipped Gaussian noise on every target action,
// before M3DDPG's move), delayed actor and target updates (rounds d, 2d, ...), a quantile
// critic (the actor climbs the quantiles' mean), and K critic steps per round, agent i's k-th
// on batch k * N + i of Update's input (its actor and nature on the last). R-MADDPG's nature
// still gives the critic target's reward. All off by default.
#ifndef RMARL_LEARNER_MULTI_AGENT_DDPG_H_
#define RMARL_LEARNER_MULTI_AGENT_DDPG_H_

#include <ATen/core/Generator.h>
#include <torch/nn.h>

#include <memory>
#include <vector>

#include "learner/agent_pool.h"

#include "absl/status/statusor.h"
#include "models/action_head.h"
#include "models/dense.h"
#include "models/gumbel.h"
#include "models/networks.h"
#include "learner/algorithm.h"
#include "rmarl/v1/config.pb.h"

namespace rmarl::learner {

namespace ddpg_internal {
struct AgentWork;
}  // namespace ddpg_internal

enum class Rule { kMaddpg, kM3ddpg, kRmaddpg };
// R-MADDPG's nature (rmarl.v1.NatureForm): what replaces agent i's reward in its critic target.
//   kModelBox:  Rhat_i(x, a) + rho * tanh(M_i(x, a)); Rhat_i least squares on r~, M_i descends
//               on its own output.
//   kSampleBox: r~_i + rho * tanh(N_i(x, a)); N_i descends.
//   kPenalized: N_i(x, a), trained on mean N + (N - r~)^2 / (2 rho) (minimiser r~ - rho).
//   kModelBall: Rhat_i(x, a) - rho * prod_j <a_j, p_j> / |p_j|_2, p_j = softmax of actor j's
//               logits at o_j: the worst case of the L2 ball of radius rho around Rhat_i(s, .)
//               over joint actions, against the product policy (no adversarial network).
enum class NatureForm { kModelBox, kSampleBox, kPenalized, kModelBall };

struct DdpgOptions {
  std::vector<int64_t> obs_dims;   // Per agent, in agent order.
  std::vector<Rule> rules;         // Per agent; empty: MADDPG for every agent.
  std::vector<bool> adversary;     // Per agent (team membership for M3DDPG's rates).
  double m3ddpg_adv_eps = 1e-3;    // Rate for agents of the other team.
  double m3ddpg_adv_eps_s = 1e-5;  // Rate for teammates.
  bool m3ddpg_reference_quirks = false;
  NatureForm nature_form = NatureForm::kModelBox;
  double nature_rho = 0.0;  // kappa * lambda: half-width of the reward uncertainty set.
  double lr_nature = 1e-2;
  double lr_reward_model = 0.0;          // 0: lr_nature.
  bool nature_target_init_copy = false;  // Nature targets start as copies (or per the preset).
  // Agents of one team share one reward model fit to the team's mean noisy reward, when
  // shared_reward says team members receive one reward (simple_spread).
  bool reward_model_per_team = false;
  bool shared_reward = false;
  bool reward_model_next_state = false;  // Rhat(x') instead of Rhat(x, a).
  int64_t action_dim = 5;  // Every agent's action width when action_parts is empty.
  // Per agent, the widths of its action's categorical parts in order (movement, then
  // communication), each its own Gumbel-softmax, the critic seeing their concatenation;
  // empty: one part of action_dim for every agent. FromConfig takes them from the scenario.
  std::vector<models::ActionParts> action_parts;
  // Agent's parts and width (action_parts[agent], or {action_dim} when action_parts is empty).
  const models::ActionParts& PartsOf(size_t agent) const;
  int64_t ActionDimOf(size_t agent) const;
  // Per agent, whether its action is a CONTINUOUS box (a sigmoid-squashed deterministic actor,
  // models/action_head.h) rather than categorical parts; empty: every agent categorical.
  std::vector<bool> continuous;
  bool ContinuousOf(size_t agent) const { return !continuous.empty() && continuous[agent]; }
  models::ActionSpec SpecOf(size_t agent) const {
    return {ContinuousOf(agent) ? models::ActionKind::kBox : models::ActionKind::kCategorical,
            PartsOf(agent)};
  }
  double lr_actor = 1e-2;
  double lr_critic = 1e-2;
  double gamma = 0.95;
  double tau = 0.01;
  int64_t hidden = 64;
  double grad_clip_norm = 0.5;
  bool per_tensor_clip = true;  // false: one global norm per network.
  double actor_reg = 1e-3;
  bool target_init_copy = false;            // openai-tf: targets are initialized independently.
  bool train_with_softmax_actions = false;  // robust-marl-pytorch: deterministic softmax.
  models::Init init = models::Init::kGlorotUniform;
  uint64_t seed = 1;
  models::NoiseSource noise;  // Overrides the seeded Gumbel noise (tests); not checkpointed.
                              // With parallel_agents it is called from several threads.
  bool parallel_agents = false;  // learner.parallel_agents: Jacobi rounds on a thread pool.
  int threads = 0;               // learner.threads: the pool's size; 0: the machine's cores.
  // The reward-noise remedies (config.proto's AlgorithmConfig says what each does), for
  // every rule; at these defaults the update is the one above, bit for bit.
  bool twin_critics = false;
  double target_smoothing_sigma = 0.0;
  double target_smoothing_clip = 0.5;
  int policy_delay = 1;
  int critic_quantiles = 0;  // 0: a scalar critic.
  int critic_steps = 1;      // algorithm.critic_steps_per_update.
  // Overrides the seeded N(0, 1) draws of the target smoothing (tests); not checkpointed.
  // With parallel_agents it is called from several threads.
  models::NoiseSource smoothing_noise;
  // The critics' output width: critic_quantiles, or 1.
  int64_t CriticOutputs() const { return critic_quantiles > 0 ? critic_quantiles : 1; }

  // The options a config implies for agents with these dims and roles.
  static DdpgOptions FromConfig(const v1::ExperimentConfig& config, std::vector<int64_t> obs_dims,
                                std::vector<bool> adversary);
  absl::Status Validate() const;
};

class MultiAgentDdpg final : public Algorithm {
 public:
  static absl::StatusOr<std::unique_ptr<MultiAgentDdpg>> Create(DdpgOptions options);

  UpdateStats Update(absl::Span<const Batch> batches) override;
  void ExportPolicies(models::NamedTensors* out) const override;
  absl::Status Save(const std::string& path) const override;
  absl::Status Load(const std::string& path) override;
  int64_t updates() const override { return updates_; }

  int num_agents() const { return static_cast<int>(agents_.size()); }
  Rule rule(int i) const { return agents_[i].rule; }
  // Threads of the parallel rounds (0: sequential rounds).
  int pool_threads() const { return pool_ ? pool_->threads() : 0; }
  models::Mlp& actor(int i) { return agents_[i].actor; }
  models::Mlp& critic(int i) { return agents_[i].critic; }
  models::Mlp& target_actor(int i) { return agents_[i].target_actor; }
  models::Mlp& target_critic(int i) { return agents_[i].target_critic; }
  // twin_critics: the second critic and its target (null otherwise).
  models::Mlp& critic2(int i) { return agents_[i].critic2; }
  models::Mlp& target_critic2(int i) { return agents_[i].target_critic2; }
  // Adam steps taken so far by agent i's actor and first critic.
  int64_t actor_steps(int i) const { return agents_[i].actor_opt->steps(); }
  int64_t critic_steps(int i) const { return agents_[i].critic_opt->steps(); }
  // R-MADDPG agents: the reward model Rhat (model_box) and the adversarial head (M, or N).
  models::Mlp& reward_model(int i) { return agents_[i].reward_model; }
  models::Mlp& nature(int i) { return agents_[i].nature; }
  models::Mlp& target_reward_model(int i) { return agents_[i].target_reward_model; }
  models::Mlp& target_nature(int i) { return agents_[i].target_nature; }
  // The agents whose rewards agent i's reward model is fit to (their mean): agent i alone,
  // or its team with reward_model_per_team in a shared-reward scenario.
  const std::vector<int>& reward_group(int i) const { return agents_[i].reward_group; }
  // The (target) nature's reward for agent i at the batch's (x, a) and observed reward r~.
  torch::Tensor NatureReward(int i, const Batch& batch, bool target);
  // The reward model's input for a batch: (x, a), or x' with reward_model_next_state.
  torch::Tensor RewardModelInput(const Batch& batch) const;
  // Rate of M3DDPG's perturbation of agent j's action when agent i learns (0 for j == i).
  double Rate(int i, int j, bool critic_target) const;
  // M3DDPG: a_j + rate_j * normalize(grad_{a_j} -mean Q(x, a)) for j != i (stop-gradient),
  // a_i unchanged.
  std::vector<torch::Tensor> Perturb(int i, models::Mlp& q, const std::vector<torch::Tensor>& obs,
                                     std::vector<torch::Tensor> actions, bool critic_target);

 private:
  struct Agent {
    Rule rule = Rule::kMaddpg;
    models::Mlp actor{nullptr}, critic{nullptr}, target_actor{nullptr}, target_critic{nullptr};
    models::Mlp critic2{nullptr}, target_critic2{nullptr};  // twin_critics only.
    // kModelBox and kModelBall. With a team model every member holds the same module and
    // only the first member (the owner, which has reward_opt) trains and soft-updates it.
    models::Mlp reward_model{nullptr}, target_reward_model{nullptr};
    models::Mlp nature{nullptr}, target_nature{nullptr};  // The adversarial head, if any.
    std::vector<int> reward_group;
    std::unique_ptr<models::FlatAdam> actor_opt, critic_opt, critic2_opt, reward_opt, nature_opt;
    // The actor loss of its last step, reported on the rounds policy_delay skips (not saved).
    double last_actor_loss = 0;
    // Parallel rounds: this agent's Gumbel noise (agent 0's generator is the sequential one).
    at::Generator generator;
    models::NoiseSource noise;
    // The buffers of its critic and actor steps (ddpg_internal.h).
    std::shared_ptr<ddpg_internal::AgentWork> work;
    // Every (name, network) of this agent, for checkpoints and tests.
    std::vector<std::pair<std::string, models::Mlp>> Networks() const;
  };

  explicit MultiAgentDdpg(DdpgOptions options);
  static std::vector<Agent> BuildAgents(const DdpgOptions& options);
  // The actions of `net` at obs [B, obs_dim] through `tape`, whose pass an MlpBackward can
  // then follow: a categorical agent's (Gumbel-)softmax, one per action part; a continuous
  // agent's squash (no noise drawn). The logits go to *logits if given. `agent` owns `net`
  // (its action spec).
  torch::Tensor Act(int agent, models::Mlp& net, const torch::Tensor& obs,
                    const models::NoiseSource& noise, models::MlpTape* tape,
                    torch::Tensor* logits = nullptr);
  // An agent's step of a round, in three parts: its critic targets y_k, one per critic batch
  // (target actions, target Q, the target nature's reward); its critic steps against them and
  // its actor step (on actor rounds); and its nature's step (UpdateNature below), which reads
  // neither the critic nor the actor. Then its soft updates (on actor rounds). Sequential
  // rounds run them in this order agent by agent; parallel rounds run the parts as a task
  // graph and every soft update after it. `batches` is Update's input.
  std::vector<torch::Tensor> CriticTargets(int i, absl::Span<const Batch> batches);
  torch::Tensor CriticTarget(int i, const Batch& batch);
  void StepCriticsAndActor(int i, absl::Span<const Batch> batches,
                           const std::vector<torch::Tensor>& y, bool actor_round,
                           UpdateStats* stats);
  // One step of each critic of agent i on `batch` against y, leaving the batch's joint input
  // in the agent's work buffer; *loss and *q_mean: the first critic's, before its step.
  void StepCritics(int i, const Batch& batch, const torch::Tensor& y, double* loss, double* q_mean);
  // One critic's step on the joint input in the work buffer (squared error, or the quantile
  // Huber loss); returns its loss, *q_sum the sum of its outputs over the rows (each row's
  // mean over quantiles).
  double StepCritic(models::Mlp& net, models::FlatAdam& opt, ddpg_internal::AgentWork& w,
                    int64_t width, int64_t rows, const torch::Tensor& y, double* q_sum);
  // The actor's step against the first critic, right after StepCritics on the same batch.
  void StepActor(int i, const Batch& batch, UpdateStats* stats);
  void SoftUpdateTargets(int i);
  // Agent i's k-th critic batch of Update's input (one batch, one per agent, or one per agent
  // and critic step).
  const Batch& RoundBatch(absl::Span<const Batch> batches, int i, int k) const;
  // Whether this round (updates() + 1) steps the actors and moves the targets.
  bool ActorRound() const;
  // rules/td3.cc: target-policy smoothing of agent i's critic target's next actions.
  void SmoothTargetActions(int i, std::vector<torch::Tensor>* next_actions);
  // The agents' noise sources for parallel rounds (after agents_ and generator_ are set).
  void SetAgentNoise();
  // The rules' hooks into an agent's step; each returns its input for agents of other rules.
  // M3DDPG (rules/m3ddpg.cc): the next actions of agent i's critic target, and the actions
  // of its actor loss, perturbed.
  std::vector<torch::Tensor> CriticTargetActions(int i, const std::vector<torch::Tensor>& next_obs,
                                                 std::vector<torch::Tensor> next_actions);
  std::vector<torch::Tensor> ActorLossActions(int i, const std::vector<torch::Tensor>& obs,
                                              std::vector<torch::Tensor> actions);
  // R-MADDPG (rules/rmaddpg.cc): the reward of agent i's critic target (the target nature's),
  // and the nature's own step after the actor's.
  torch::Tensor CriticTargetReward(int i, const Batch& batch);
  void UpdateNature(int i, const Batch& batch, UpdateStats* stats);
  // prod_j <a_j, p_j> / |p_j|_2 over the batch rows (kModelBall's worst-case direction).
  torch::Tensor BallWeight(const Batch& batch, bool target);
  static std::vector<std::pair<std::string, models::FlatAdam*>> Optimizers(const Agent& a);
  void Clip(models::MlpImpl& net) const;

  DdpgOptions options_;
  std::vector<Agent> agents_;
  at::Generator generator_;
  models::NoiseSource noise_;
  int64_t updates_ = 0;
  std::unique_ptr<AgentPool> pool_;  // parallel_agents only.
};

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_MULTI_AGENT_DDPG_H_
