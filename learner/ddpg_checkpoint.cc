// MultiAgentDdpg's checkpoint: every network, optimizer state, the noise generators and the
// update count in one LibTorch archive, replaced atomically; loaded into fresh state that is
// swapped in only when every tensor is there with its shape.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/serialize.h>
#include <torch/torch.h>

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "base/file_util.h"
#include "learner/multi_agent_ddpg.h"
#include "models/checkpoint.h"

namespace rmarl::learner {

std::vector<std::pair<std::string, models::FlatAdam*>> MultiAgentDdpg::Optimizers(const Agent& a) {
  std::vector<std::pair<std::string, models::FlatAdam*>> out = {{"actor_opt", a.actor_opt.get()},
                                                                {"critic_opt", a.critic_opt.get()}};
  if (a.critic2_opt) out.emplace_back("critic2_opt", a.critic2_opt.get());
  if (a.nature_opt) out.emplace_back("nature_opt", a.nature_opt.get());
  if (a.reward_opt) out.emplace_back("reward_opt", a.reward_opt.get());
  return out;
}

absl::Status MultiAgentDdpg::Save(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  try {
    torch::serialize::OutputArchive archive;
    for (int i = 0; i < num_agents(); ++i) {
      const Agent& a = agents_[i];
      for (const auto& [name, net] : a.Networks()) {
        torch::serialize::OutputArchive sub;
        net->save(sub);
        archive.write(models::AgentKey(i, name), sub);
      }
      for (const auto& [name, opt] : Optimizers(a)) {
        for (const auto& [key, tensor] : opt->State()) {
          archive.write(models::AgentKey(i, name + "." + key), tensor);
        }
      }
    }
    archive.write(models::kGeneratorKey, generator_.get_state());
    for (int i = 1; i < num_agents(); ++i) {  // Parallel rounds' noise (agent 0 shares the above).
      archive.write(models::AgentKey(i, "generator"), agents_[i].generator.get_state());
    }
    archive.write(models::kUpdatesKey, torch::tensor({updates_}, torch::kInt64));
    archive.write(models::kNumAgentsKey,
                  torch::tensor({static_cast<int64_t>(num_agents())}, torch::kInt64));
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);  // No partial archive is left behind.
    return absl::InternalError(absl::StrCat("checkpoint ", tmp, ": ", e.what_without_backtrace()));
  }
  return CommitFileAtomically(tmp, path);
}

absl::Status MultiAgentDdpg::Load(const std::string& path) {
  // Load into fresh state and swap it in only if everything was there.
  std::vector<Agent> fresh = BuildAgents(options_);
  at::Generator generator = at::make_generator<at::CPUGeneratorImpl>(0);
  std::vector<torch::Tensor> agent_generators(num_agents());  // Undefined: not in the archive.
  int64_t updates = 0;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    const int64_t count = models::ReadInt64(archive, models::kNumAgentsKey);
    if (count != num_agents()) {
      return absl::InvalidArgumentError(absl::StrCat("checkpoint ", path, ": has ", count,
                                                     " agents, this run has ", num_agents()));
    }
    const std::string where = absl::StrCat("checkpoint ", path);
    for (int i = 0; i < num_agents(); ++i) {
      Agent& a = fresh[i];
      for (auto [name, net] : a.Networks()) {
        if (absl::Status s = models::ReadNetwork(archive, models::AgentKey(i, name), where, *net);
            !s.ok()) {
          return s;
        }
      }
      for (auto [name, opt] : Optimizers(a)) {
        std::vector<std::pair<std::string, torch::Tensor>> state;
        for (const auto& [key, unused] : opt->State()) {
          torch::Tensor t;
          archive.read(models::AgentKey(i, name + "." + key), t);
          state.emplace_back(key, t);
        }
        if (!opt->SetState(state)) {
          return absl::InvalidArgumentError(absl::StrCat(where, ": optimizer ",
                                                         models::AgentKey(i, name),
                                                         " has state of another size"));
        }
      }
    }
    torch::Tensor state;
    archive.read(models::kGeneratorKey, state);
    generator.set_state(state);
    // Checkpoints from before parallel rounds have no per-agent generators: those start over.
    for (int i = 1; i < num_agents(); ++i) {
      if (archive.try_read(models::AgentKey(i, "generator"), agent_generators[i])) {
        // A malformed state throws here, before anything is swapped in.
        at::make_generator<at::CPUGeneratorImpl>(0).set_state(agent_generators[i]);
      }
    }
    updates = models::ReadInt64(archive, models::kUpdatesKey);
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("checkpoint ", path, ": ", e.what_without_backtrace()));
  }
  agents_ = std::move(fresh);
  generator_.set_state(generator.get_state());
  SetAgentNoise();
  for (int i = 1; i < num_agents(); ++i) {
    if (agent_generators[i].defined()) agents_[i].generator.set_state(agent_generators[i]);
  }
  updates_ = updates;
  return absl::OkStatus();
}

}  // namespace rmarl::learner
