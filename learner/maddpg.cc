#include "learner/maddpg.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/serialize.h>

#include <cstdio>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/mutex.h"

namespace rmarl::learner {
namespace {

// Network construction draws from LibTorch's global generator; seeding it and building must
// not interleave with another thread doing the same.
absl::Mutex init_mu(absl::kConstInit);

torch::Tensor Cat(const std::vector<torch::Tensor>& parts) { return torch::cat(parts, /*dim=*/1); }

}  // namespace

MaddpgOptions MaddpgOptions::FromConfig(const v1::AlgorithmConfig& c, std::vector<int64_t> obs_dims,
                                        uint64_t seed) {
  MaddpgOptions o;
  o.obs_dims = std::move(obs_dims);
  o.lr_actor = c.lr_actor();
  o.lr_critic = c.lr_critic();
  o.gamma = c.gamma();
  o.tau = c.tau();
  o.hidden = c.hidden_units();
  o.grad_clip_norm = c.grad_clip_norm();
  o.per_tensor_clip = c.grad_clip() != v1::GLOBAL_NORM;
  o.actor_reg = c.actor_reg();
  o.target_init_copy = c.target_init_copy();
  o.train_with_softmax_actions = c.train_with_softmax_actions();
  o.init = c.preset() == "robust-marl-pytorch" ? models::Init::kTorchDefault
                                               : models::Init::kGlorotUniform;
  o.seed = seed;
  return o;
}

absl::Status MaddpgOptions::Validate() const {
  if (obs_dims.empty()) return absl::InvalidArgumentError("agents: at least one agent is needed");
  for (size_t i = 0; i < obs_dims.size(); ++i) {
    if (obs_dims[i] < 1)
      return absl::InvalidArgumentError(absl::StrCat("agents[", i, "].obs_dim: must be >= 1"));
  }
  if (!(lr_actor > 0) || !(lr_critic > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("algorithm.lr_", lr_actor > 0 ? "critic" : "actor", ": must be > 0"));
  }
  if (!(gamma >= 0 && gamma <= 1))
    return absl::InvalidArgumentError("algorithm.gamma: must be in [0, 1]");
  if (!(tau > 0 && tau <= 1)) return absl::InvalidArgumentError("algorithm.tau: must be in (0, 1]");
  if (hidden < 1) return absl::InvalidArgumentError("algorithm.hidden_units: must be >= 1");
  if (!(grad_clip_norm > 0))
    return absl::InvalidArgumentError("algorithm.grad_clip_norm: must be > 0");
  return absl::OkStatus();
}

std::vector<Maddpg::Agent> Maddpg::BuildAgents(const MaddpgOptions& o) {
  int64_t joint = 0;
  for (int64_t d : o.obs_dims) joint += d + o.action_dim;
  absl::MutexLock lock(&init_mu);
  torch::manual_seed(o.seed);
  std::vector<Agent> agents(o.obs_dims.size());
  for (size_t i = 0; i < agents.size(); ++i) {
    Agent& a = agents[i];
    a.actor = models::MakeActor(o.obs_dims[i], o.hidden, o.init, o.action_dim);
    a.critic = models::MakeCentralized(joint, o.hidden, o.init);
    a.target_actor = models::MakeActor(o.obs_dims[i], o.hidden, o.init, o.action_dim);
    a.target_critic = models::MakeCentralized(joint, o.hidden, o.init);
    if (o.target_init_copy) {
      models::CopyParameters(*a.actor, *a.target_actor);
      models::CopyParameters(*a.critic, *a.target_critic);
    }
    a.actor_opt = std::make_unique<torch::optim::Adam>(
        a.actor->parameters(), torch::optim::AdamOptions(o.lr_actor).eps(1e-8));
    a.critic_opt = std::make_unique<torch::optim::Adam>(
        a.critic->parameters(), torch::optim::AdamOptions(o.lr_critic).eps(1e-8));
  }
  return agents;
}

absl::StatusOr<std::unique_ptr<Maddpg>> Maddpg::Create(MaddpgOptions options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::unique_ptr<Maddpg>(new Maddpg(std::move(options)));
}

Maddpg::Maddpg(MaddpgOptions options)
    : options_(std::move(options)),
      agents_(BuildAgents(options_)),
      generator_(at::make_generator<at::CPUGeneratorImpl>(options_.seed ^ 0x9e3779b97f4a7c15ULL)) {
  noise_ = options_.noise ? options_.noise : models::UniformNoise(generator_);
}

torch::Tensor Maddpg::Act(models::Mlp& net, const torch::Tensor& obs, torch::Tensor* logits) {
  torch::Tensor z = net->forward(obs);
  if (logits != nullptr) *logits = z;
  return options_.train_with_softmax_actions ? torch::softmax(z, -1)
                                             : models::GumbelSoftmax(z, noise_);
}

void Maddpg::Clip(torch::nn::Module& net) const {
  if (options_.per_tensor_clip) {
    models::ClipGradPerTensor(net, options_.grad_clip_norm);
  } else {
    models::ClipGradGlobalNorm(net, options_.grad_clip_norm);
  }
}

void Maddpg::UpdateAgent(int i, const Batch& b, UpdateStats* stats) {
  Agent& me = agents_[i];
  const int n = num_agents();
  std::vector<torch::Tensor> obs, actions, next_obs, next_actions;
  for (int j = 0; j < n; ++j) {
    obs.push_back(b.agents[j].obs);
    actions.push_back(b.agents[j].action);
    next_obs.push_back(b.agents[j].next_obs);
  }
  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    for (int j = 0; j < n; ++j) next_actions.push_back(Act(agents_[j].target_actor, next_obs[j]));
    next_obs.insert(next_obs.end(), next_actions.begin(), next_actions.end());
    const torch::Tensor target_q = me.target_critic->forward(Cat(next_obs)).squeeze(-1);
    y = b.agents[i].reward + options_.gamma * (1.0 - b.done) * target_q;
  }
  std::vector<torch::Tensor> joint = obs;
  joint.insert(joint.end(), actions.begin(), actions.end());
  const torch::Tensor q = me.critic->forward(Cat(joint)).squeeze(-1);
  const torch::Tensor critic_loss = (q - y).pow(2).mean();
  me.critic_opt->zero_grad();
  critic_loss.backward();
  Clip(*me.critic);
  me.critic_opt->step();

  torch::Tensor logits;
  joint[n + i] = Act(me.actor, obs[i], &logits);
  const torch::Tensor actor_loss =
      -me.critic->forward(Cat(joint)).mean() + options_.actor_reg * logits.pow(2).mean();
  me.actor_opt->zero_grad();
  actor_loss.backward();
  Clip(*me.actor);
  me.actor_opt->step();

  models::SoftUpdate(*me.actor, *me.target_actor, options_.tau);
  models::SoftUpdate(*me.critic, *me.target_critic, options_.tau);
  stats->critic_loss[i] = critic_loss.item<double>();
  stats->actor_loss[i] = actor_loss.item<double>();
  stats->q_mean[i] = q.mean().item<double>();
}

UpdateStats Maddpg::Update(absl::Span<const Batch> batches) {
  const int n = num_agents();
  UpdateStats stats;
  stats.critic_loss.assign(n, 0.0);
  stats.actor_loss.assign(n, 0.0);
  stats.q_mean.assign(n, 0.0);
  for (int i = 0; i < n; ++i) UpdateAgent(i, batches.size() == 1 ? batches[0] : batches[i], &stats);
  ++updates_;
  return stats;
}

void Maddpg::ExportPolicies(models::NamedTensors* out) const {
  for (int i = 0; i < num_agents(); ++i) {
    models::ExportWeights(*agents_[i].actor, absl::StrCat("agent", i, ".policy"), out);
  }
}

absl::Status Maddpg::Save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  try {
    torch::serialize::OutputArchive archive;
    for (int i = 0; i < num_agents(); ++i) {
      const Agent& a = agents_[i];
      const std::string p = absl::StrCat("agent", i, ".");
      for (const auto& [name, net] : {std::pair{"actor", a.actor}, std::pair{"critic", a.critic},
                                      std::pair{"target_actor", a.target_actor},
                                      std::pair{"target_critic", a.target_critic}}) {
        torch::serialize::OutputArchive sub;
        net->save(sub);
        archive.write(p + name, sub);
      }
      torch::serialize::OutputArchive actor_opt, critic_opt;
      a.actor_opt->save(actor_opt);
      a.critic_opt->save(critic_opt);
      archive.write(p + "actor_opt", actor_opt);
      archive.write(p + "critic_opt", critic_opt);
    }
    archive.write("generator", generator_.get_state());
    archive.write("updates", torch::tensor({updates_}, torch::kInt64));
    archive.write("num_agents", torch::tensor({static_cast<int64_t>(num_agents())}, torch::kInt64));
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    return absl::InternalError(absl::StrCat("checkpoint ", tmp, ": ", e.what_without_backtrace()));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return absl::InternalError(absl::StrCat("checkpoint: rename ", tmp, ": ", ec.message()));
  return absl::OkStatus();
}

absl::Status Maddpg::Load(const std::string& path) {
  // Load into fresh state and swap it in only if everything was there.
  std::vector<Agent> fresh = BuildAgents(options_);
  at::Generator generator = at::make_generator<at::CPUGeneratorImpl>(0);
  int64_t updates = 0;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    torch::Tensor count;
    archive.read("num_agents", count);
    if (count.item<int64_t>() != num_agents()) {
      return absl::InvalidArgumentError(absl::StrCat("checkpoint ", path, ": has ",
                                                     count.item<int64_t>(),
                                                     " agents, this run has ", num_agents()));
    }
    for (int i = 0; i < num_agents(); ++i) {
      Agent& a = fresh[i];
      const std::string p = absl::StrCat("agent", i, ".");
      for (auto [name, net] : {std::pair{"actor", a.actor}, std::pair{"critic", a.critic},
                               std::pair{"target_actor", a.target_actor},
                               std::pair{"target_critic", a.target_critic}}) {
        torch::serialize::InputArchive sub;  // The holder copy shares the module.
        archive.read(p + name, sub);
        std::vector<std::vector<int64_t>> shapes;
        for (const auto& param : net->parameters()) shapes.push_back(param.sizes().vec());
        net->load(sub);  // Replaces tensors whatever their shape: check them after.
        const auto loaded = net->named_parameters();
        for (size_t k = 0; k < loaded.size(); ++k) {
          if (loaded[k].value().sizes().vec() != shapes[k]) {
            return absl::InvalidArgumentError(
                absl::StrCat("checkpoint ", path, ": tensor ", p, name, ".", loaded[k].key(),
                             " has shape [", absl::StrJoin(loaded[k].value().sizes().vec(), ", "),
                             "], this run needs [", absl::StrJoin(shapes[k], ", "), "]"));
          }
        }
      }
      torch::serialize::InputArchive actor_opt, critic_opt;
      archive.read(p + "actor_opt", actor_opt);
      archive.read(p + "critic_opt", critic_opt);
      a.actor_opt->load(actor_opt);
      a.critic_opt->load(critic_opt);
    }
    torch::Tensor state, updates_tensor;
    archive.read("generator", state);
    generator.set_state(state);
    archive.read("updates", updates_tensor);
    updates = updates_tensor.item<int64_t>();
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("checkpoint ", path, ": ", e.what_without_backtrace()));
  }
  agents_ = std::move(fresh);
  generator_.set_state(generator.get_state());
  updates_ = updates;
  return absl::OkStatus();
}

}  // namespace rmarl::learner
