#include "learner/training_probe.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "base/rng.h"
#include "base/status_macros.h"
#include "config/config.h"
#include "envs/vector_env.h"
#include "learner/multi_agent_ddpg.h"
#include "models/action_head.h"
#include "models/gumbel.h"

namespace rmarl::learner {

// The probe's own random streams: never the trainer's.
struct TrainingProbe::Rng {
  explicit Rng(uint64_t seed)
      : uniform(at::make_generator<at::CPUGeneratorImpl>(DeriveSeed(seed, 1))),
        gaussian(at::make_generator<at::CPUGeneratorImpl>(DeriveSeed(seed, 2))),
        noise(models::UniformNoise(uniform)) {}
  at::Generator uniform, gaussian;
  models::NoiseSource noise;
};

namespace {

constexpr uint64_t kProbeSeedTag = 0x70726f6265;  // "probe": apart from training's seeds.

// A [rows, n] critic output as one value per row (the mean of several outputs).
torch::Tensor Value(const torch::Tensor& out) { return out.dim() == 2 ? out.mean(1) : out; }

std::vector<double> ToVector(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kDouble).contiguous();
  return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

std::vector<double> BootstrappedReturns(const std::vector<double>& rewards, double gamma,
                                        double tail) {
  std::vector<double> g(rewards.size());
  double next = tail;
  for (size_t t = rewards.size(); t-- > 0;) {
    next = rewards[t] + gamma * next;
    g[t] = next;
  }
  return g;
}

double RSquared(const std::vector<double>& truth, const std::vector<double>& pred) {
  const double m = Mean(truth);
  double res = 0, tot = 0;
  for (size_t k = 0; k < truth.size(); ++k) {
    res += (truth[k] - pred[k]) * (truth[k] - pred[k]);
    tot += (truth[k] - m) * (truth[k] - m);
  }
  return tot > 0 ? 1.0 - res / tot : std::numeric_limits<double>::quiet_NaN();
}

std::vector<std::string> ProbeColumnNames(int num_agents) {
  std::vector<std::string> names = {"episodes", "env_steps", "updates"};
  for (int k = 0; k < num_agents; ++k) {
    for (const char* s : {"q_mean", "td_true_mse", "td_trained_mse", "target_var",
                          "overestimation", "overestimation_t0", "target_reward_r2",
                          "reward_model_r2", "policy_entropy"}) {
      names.push_back(absl::StrCat("agent", k, "_", s));
    }
  }
  return names;
}

TrainingProbe::TrainingProbe(v1::ExperimentConfig config, int games)
    : config_(std::move(config)),
      games_(games),
      rng_(std::make_unique<Rng>(DeriveSeed(config_.seed(), kProbeSeedTag))) {}

TrainingProbe::~TrainingProbe() = default;

absl::StatusOr<std::unique_ptr<TrainingProbe>> TrainingProbe::Create(
    const v1::ExperimentConfig& config, int games) {
  if (games < 1) return absl::InvalidArgumentError("--diagnose_games: must be >= 1");
  if (IsExternalGame(config)) {
    return absl::InvalidArgumentError(
        "--diagnose_every: probes play the built-in games only, not an external game");
  }
  auto probe = std::unique_ptr<TrainingProbe>(new TrainingProbe(config, games));
  RMARL_ASSIGN_OR_RETURN(probe->vec_,
                         envs::VectorEnv::Create(config.env().scenario(), games,
                                                 DeriveSeed(config.seed(), kProbeSeedTag),
                                                 EnvOptionsFor(config)));
  return probe;
}

absl::StatusOr<std::vector<ProbeStats>> TrainingProbe::Run(MultiAgentDdpg& algo,
                                                           int64_t env_steps) {
  torch::NoGradGuard no_grad;
  envs::VectorEnv& vec = *vec_;
  const envs::ScenarioInfo& info = vec.info();
  const int n = info.num_agents(), k = games_;
  const int64_t steps = config_.env().episode_limit();
  const double gamma = config_.algorithm().gamma();
  const bool box = config_.env().action_space() == v1::CONTINUOUS;
  const v1::ExplorationConfig& explore = config_.algorithm().exploration();
  const double sigma =
      models::NoiseScaleAt(explore.noise_scale(), explore.final_noise_scale(),
                           explore.decay_env_steps(), env_steps);
  auto spec = [&](int i) {
    return models::ActionSpec{box ? models::ActionKind::kBox : models::ActionKind::kCategorical,
                              info.agents[i].part_dims()};
  };
  vec.Reset(DeriveSeed(DeriveSeed(config_.seed(), kProbeSeedTag), ++probes_));
  // Per agent, the episode's rows in step order: [steps * k, dim] once stacked.
  std::vector<std::vector<torch::Tensor>> obs(n), act(n), next_obs(n), reward(n), noisy(n);
  for (int64_t t = 0; t < steps; ++t) {
    std::vector<std::vector<float>> a(n);
    std::vector<absl::Span<const float>> spans;
    for (int i = 0; i < n; ++i) {
      const torch::Tensor o =
          torch::from_blob(const_cast<float*>(vec.obs(i).data()), {k, info.agents[i].obs_dim})
              .clone();
      const torch::Tensor ai = models::ExploringAction(algo.actor(i)->forward(o), spec(i),
                                                       rng_->noise, rng_->gaussian, sigma)
                                   .contiguous();
      obs[i].push_back(o);
      act[i].push_back(ai);
      a[i].assign(ai.data_ptr<float>(), ai.data_ptr<float>() + ai.numel());
      spans.emplace_back(a[i]);
    }
    RMARL_RETURN_IF_ERROR(vec.Step(spans));
    for (int i = 0; i < n; ++i) {
      next_obs[i].push_back(
          torch::from_blob(const_cast<float*>(vec.next_obs(i).data()), {k, info.agents[i].obs_dim})
              .clone());
      reward[i].push_back(
          torch::from_blob(const_cast<float*>(vec.rewards(i).data()), {k}).clone());
      noisy[i].push_back(
          torch::from_blob(const_cast<float*>(vec.noisy_rewards(i).data()), {k}).clone());
    }
  }
  (void)vec.TakeFinishedEpisodes();
  // Rows t * k + e: step t of game e.
  Batch b;
  std::vector<torch::Tensor> all_obs, all_act, all_next, next_act, last_obs, last_act;
  for (int i = 0; i < n; ++i) {
    AgentBatch ab;
    ab.obs = torch::cat(obs[i]);
    ab.action = torch::cat(act[i]);
    ab.next_obs = torch::cat(next_obs[i]);
    ab.reward = torch::cat(StoresTrueReward(config_.algorithm(), info.agents[i].adversary)
                               ? reward[i]
                               : noisy[i]);
    all_obs.push_back(ab.obs);
    all_act.push_back(ab.action);
    all_next.push_back(ab.next_obs);
    next_act.push_back(
        models::DeterministicAction(algo.target_actor(i)->forward(ab.next_obs), spec(i)));
    last_obs.push_back(next_obs[i].back());
    last_act.push_back(models::DeterministicAction(algo.actor(i)->forward(last_obs.back()), spec(i)));
    b.agents.push_back(std::move(ab));
  }
  b.done = torch::zeros({steps * k});
  auto joint = [](std::vector<torch::Tensor> o, const std::vector<torch::Tensor>& a) {
    o.insert(o.end(), a.begin(), a.end());
    return torch::cat(o, 1);
  };
  const torch::Tensor x = joint(all_obs, all_act), x_next = joint(all_next, next_act),
                      x_last = joint(last_obs, last_act);
  std::vector<ProbeStats> out(n);
  for (int i = 0; i < n; ++i) {
    ProbeStats& s = out[i];
    const torch::Tensor q = Value(algo.critic(i)->forward(x)).reshape({-1});
    const torch::Tensor q_next = Value(algo.target_critic(i)->forward(x_next)).reshape({-1});
    const torch::Tensor r_true = torch::cat(reward[i]);
    const torch::Tensor r_trained = algo.rule(i) == Rule::kRmaddpg
                                        ? algo.NatureReward(i, b, /*target=*/true).reshape({-1})
                                        : b.agents[i].reward;
    const torch::Tensor y_true = r_true + gamma * q_next, y = r_trained + gamma * q_next;
    s.q_mean = q.mean().item<double>();
    s.td_true_mse = (q - y_true).pow(2).mean().item<double>();
    s.td_trained_mse = (q - y).pow(2).mean().item<double>();
    s.target_var = y.var(/*unbiased=*/false).item<double>();
    s.target_reward_r2 = RSquared(ToVector(r_true), ToVector(r_trained));
    if (!algo.reward_model(i).is_empty()) {
      s.reward_model_r2 = RSquared(
          ToVector(r_true),
          ToVector(algo.reward_model(i)->forward(algo.RewardModelInput(b)).reshape({-1})));
    } else {
      s.reward_model_r2 = std::numeric_limits<double>::quiet_NaN();
    }
    // The actor's deterministic action distribution: the entropy of each part's softmax,
    // summed over parts, in nats (a continuous actor has none).
    if (box) {
      s.policy_entropy = std::numeric_limits<double>::quiet_NaN();
    } else {
      const torch::Tensor logits = algo.actor(i)->forward(b.agents[i].obs);
      torch::Tensor h = torch::zeros({logits.size(0)});
      int64_t off = 0;
      for (int64_t d : info.agents[i].part_dims()) {
        const torch::Tensor lp = torch::log_softmax(logits.slice(1, off, off + d), 1);
        h = h - (lp.exp() * lp).sum(1);
        off += d;
      }
      s.policy_entropy = h.mean().item<double>();
    }
    // Overestimation, game by game: rows t * k + e.
    const std::vector<double> qv = ToVector(q), rv = ToVector(r_true),
                              tail = ToVector(Value(algo.critic(i)->forward(x_last)).reshape({-1}));
    double over = 0, over0 = 0;
    for (int e = 0; e < k; ++e) {
      std::vector<double> r(steps);
      for (int64_t t = 0; t < steps; ++t) r[t] = rv[t * k + e];
      const std::vector<double> g = BootstrappedReturns(r, gamma, tail[e]);
      for (int64_t t = 0; t < steps; ++t) over += qv[t * k + e] - g[t];
      over0 += qv[e] - g[0];
    }
    s.overestimation = over / static_cast<double>(steps * k);
    s.overestimation_t0 = over0 / k;
  }
  return out;
}

}  // namespace rmarl::learner
