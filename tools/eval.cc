#include "tools/eval.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/serialize.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "codec/policy_export.h"
#include "config/config.h"
#include "config/policy_header.h"
#include "models/checkpoint.h"
#include "models/action_head.h"
#include "models/gumbel.h"
#include "models/networks.h"
#include "models/weights.h"
#include "base/status_macros.h"
#include "envs/vector_env.h"
#include "tools/run_actors.h"

namespace rmarl::tools {

using Run = RunActors;

namespace {

absl::StatusOr<RunActors> LoadRunConfig(const std::string& dir, const envs::ScenarioInfo* expect,
                                        envs::ScenarioInfo* info) {
  RunActors run;
  const std::string config_path = dir + "/config.textproto";
  if (!std::filesystem::exists(config_path)) {
    return absl::NotFoundError(absl::StrCat(
        dir, ": not a training run (needs config.textproto, and policy.rmpol or algorithm.ckpt)"));
  }
  RMARL_ASSIGN_OR_RETURN(run.config, LoadCompleteExperimentConfig(config_path));
  RMARL_ASSIGN_OR_RETURN(*info, GameInfoFor(run.config.env()));
  if (expect != nullptr && info->name != expect->name) {
    return absl::InvalidArgumentError(
        absl::StrCat(dir, ": a run of ", info->name, ", the other team's run is ", expect->name,
                     " (both teams must come from the same scenario)"));
  }
  return run;
}

models::Mlp MakeRunActor(const RunActors& run, const envs::AgentInfo& a) {
  return models::MakeActor(a.obs_dim, run.config.algorithm().hidden_units(),
                           models::Init::kGlorotUniform, a.action_dim);
}

}  // namespace

absl::StatusOr<RunActors> LoadRunActorsFromCheckpoint(const std::string& dir,
                                                      const envs::ScenarioInfo* expect) {
  envs::ScenarioInfo info;
  RMARL_ASSIGN_OR_RETURN(RunActors run, LoadRunConfig(dir, expect, &info));
  const std::string ckpt_path = dir + "/algorithm.ckpt";
  if (!std::filesystem::exists(ckpt_path)) {
    return absl::NotFoundError(absl::StrCat(ckpt_path, ": no such file"));
  }
  run.source = ckpt_path;
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(ckpt_path);
    const int64_t count = models::ReadInt64(archive, models::kNumAgentsKey);
    if (count != info.num_agents()) {
      return absl::InvalidArgumentError(absl::StrCat(ckpt_path, ": ", count, " agents, ",
                                                     info.name, " has ", info.num_agents()));
    }
    run.updates = static_cast<uint64_t>(models::ReadInt64(archive, models::kUpdatesKey));
    for (int i = 0; i < info.num_agents(); ++i) {
      models::Mlp net = MakeRunActor(run, info.agents[i]);
      if (absl::Status s = models::ReadNetwork(archive, models::AgentKey(i, "actor"), ckpt_path,
                                               *net);
          !s.ok()) {
        return absl::InvalidArgumentError(
            absl::StrCat(s.message(), " (the config's hidden_units is ",
                         run.config.algorithm().hidden_units(), ")"));
      }
      run.actors.push_back(net);
    }
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(absl::StrCat(ckpt_path, ": ", e.what_without_backtrace()));
  }
  return run;
}

absl::StatusOr<RunActors> LoadRunActors(const std::string& dir, const envs::ScenarioInfo* expect) {
  const std::string policy_path = absl::StrCat(dir, "/", kPolicyExportFile);
  if (!std::filesystem::exists(policy_path)) {
    if (std::filesystem::exists(dir + "/algorithm.ckpt")) {
      return LoadRunActorsFromCheckpoint(dir, expect);
    }
    if (std::filesystem::exists(dir + "/config.textproto")) {
      return absl::NotFoundError(absl::StrCat(
          dir, ": a run without a policy (no policy.rmpol, and no algorithm.ckpt to read it "
               "from); a run writes policy.rmpol at its first checkpoint"));
    }
  }
  envs::ScenarioInfo info;
  RMARL_ASSIGN_OR_RETURN(RunActors run, LoadRunConfig(dir, expect, &info));
  RMARL_ASSIGN_OR_RETURN(const v1::PolicyExport e, ReadPolicyExport(policy_path));
  RMARL_RETURN_IF_ERROR(CheckPolicyHeader(e, run.config, info, policy_path));
  run.source = policy_path;
  run.updates = e.updates();
  for (int i = 0; i < info.num_agents(); ++i) {
    models::Mlp net = MakeRunActor(run, info.agents[i]);
    if (absl::Status s = models::ImportWeights(e.tensors(), absl::StrCat("agent", i, ".policy"),
                                               *net);
        !s.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(policy_path, ": ", s.message()));
    }
    run.actors.push_back(net);
  }
  return run;
}

v1::PolicyExport PolicyExportOf(const RunActors& run, const envs::ScenarioInfo& info) {
  v1::PolicyExport e = PolicyHeaderFor(run.config, info);
  for (size_t i = 0; i < run.actors.size(); ++i) {
    models::ExportWeights(*run.actors[i], absl::StrCat("agent", i, ".policy"), e.mutable_tensors());
  }
  e.set_updates(run.updates);
  return e;
}

namespace {

// Plays o.episodes episodes with `policy` (one network per agent; `box`: continuous actions,
// sampled with `sigma`) and returns, per episode,
// the scenario's metrics then the agents' and (if any) the adversaries' team true returns.
absl::StatusOr<std::vector<std::vector<double>>> Rollout(const EvalOptions& o,
                                                         const envs::ScenarioInfo& info,
                                                         envs::VectorEnv& vec,
                                                         const std::vector<models::Mlp*>& policy,
                                                         bool box, double sigma) {
  const int n = info.num_agents(), k = vec.num_envs();
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(o.seed * 7919 + 3);
  at::Generator gaussian = at::make_generator<at::CPUGeneratorImpl>(o.seed * 104729 + 5);
  const models::NoiseSource noise = models::UniformNoise(gen);
  torch::InferenceMode guard;
  std::vector<std::vector<double>> values;
  std::vector<std::vector<float>> obs(n), actions(n);
  int64_t last_shown = -1;
  while (static_cast<int64_t>(values.size()) < o.episodes) {
    std::vector<absl::Span<const float>> spans;
    for (int i = 0; i < n; ++i) {
      obs[i].assign(vec.obs(i).begin(), vec.obs(i).end());
      const torch::Tensor x = torch::from_blob(obs[i].data(), {k, info.agents[i].obs_dim});
      const torch::Tensor logits = (*policy[i])->forward(x);
      const models::ActionSpec spec{box ? models::ActionKind::kBox
                                        : models::ActionKind::kCategorical,
                                    info.agents[i].part_dims()};
      const torch::Tensor a =
          (o.sample ? models::ExploringAction(logits, spec, noise, gaussian, sigma)
                    : models::DeterministicAction(logits, spec))
              .contiguous();
      actions[i].assign(a.data_ptr<float>(), a.data_ptr<float>() + a.numel());
      spans.emplace_back(actions[i]);
    }
    RMARL_RETURN_IF_ERROR(vec.Step(spans));
    for (const envs::EpisodeSummary& e : vec.TakeFinishedEpisodes()) {
      if (static_cast<int64_t>(values.size()) >= o.episodes) break;
      std::vector<double> v(e.metrics.begin(), e.metrics.end());
      double team[2] = {0, 0};
      for (int i = 0; i < n; ++i) team[info.agents[i].adversary ? 1 : 0] += e.true_return[i];
      v.push_back(team[0]);
      if (info.num_adversaries() > 0) v.push_back(team[1]);
      values.push_back(std::move(v));
    }
    if (o.progress && static_cast<int64_t>(values.size()) != last_shown) {
      last_shown = static_cast<int64_t>(values.size());
      std::fprintf(stderr, "\reval %s: %lld/%lld episodes", info.name.c_str(),
                   static_cast<long long>(last_shown), static_cast<long long>(o.episodes));
    }
  }
  if (o.progress) std::fprintf(stderr, "\n");
  return values;
}

// Mean, 95% half-width and standard deviation of every column of `values`.
std::vector<MetricStat> Summarize(const std::vector<std::string>& names,
                                  const std::vector<std::vector<double>>& values) {
  std::vector<MetricStat> out;
  for (size_t m = 0; m < names.size(); ++m) {
    double sum = 0, sq = 0;
    for (const auto& v : values) sum += v[m];
    const double mean = sum / values.size();
    for (const auto& v : values) sq += (v[m] - mean) * (v[m] - mean);
    const double sd = values.size() > 1 ? std::sqrt(sq / (values.size() - 1)) : 0.0;
    out.push_back({names[m], mean, 1.96 * sd / std::sqrt(static_cast<double>(values.size())), sd});
  }
  return out;
}

}  // namespace

absl::StatusOr<EvalResult> Evaluate(const EvalOptions& o) {
  if (o.episodes < 1) return absl::InvalidArgumentError("--episodes: must be >= 1");
  if (o.envs < 1) return absl::InvalidArgumentError("--envs: must be >= 1");
  RMARL_ASSIGN_OR_RETURN(Run agents, LoadRunActors(o.agents_run, nullptr));
  if (IsExternalGame(agents.config)) {
    return absl::InvalidArgumentError(absl::StrCat(
        o.agents_run, ": trained on the external game '", agents.config.env().scenario(),
        "', which only its Python code can play: evaluate it with rmarl.Policy.load(run_dir)"));
  }
  RMARL_ASSIGN_OR_RETURN(std::unique_ptr<envs::Scenario> scenario,
                         envs::CreateScenario(agents.config.env().scenario()));
  const envs::ScenarioInfo& info = scenario->info();
  Run adversaries;
  const bool same = o.adversaries_run.empty() || o.adversaries_run == o.agents_run;
  if (!same) {
    RMARL_ASSIGN_OR_RETURN(adversaries, LoadRunActors(o.adversaries_run, &info));
    if (adversaries.config.env().action_space() != agents.config.env().action_space()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--adversaries_run: its env.action_space is ",
          v1::ActionSpace_Name(adversaries.config.env().action_space()), ", the agents' run's is ",
          v1::ActionSpace_Name(agents.config.env().action_space()),
          " (both teams must play one action space)"));
    }
  }
  envs::EnvOptions env_options = EnvOptionsFor(agents.config);
  if (o.lambda >= 0) env_options.reward_uncertainty.lambda = o.lambda;
  const int k = static_cast<int>(std::min<int64_t>(o.envs, o.episodes));
  RMARL_ASSIGN_OR_RETURN(std::unique_ptr<envs::VectorEnv> vec,
                         envs::VectorEnv::Create(info.name, k, o.seed, env_options));
  std::vector<models::Mlp*> policy(info.num_agents());
  for (int i = 0; i < info.num_agents(); ++i) {
    policy[i] = info.agents[i].adversary && !same ? &adversaries.actors[i] : &agents.actors[i];
  }
  // Continuous runs sample with the exploration sigma their actors ended on.
  const v1::ExplorationConfig& x = agents.config.algorithm().exploration();
  const double sigma = x.decay_env_steps() > 0 ? x.final_noise_scale() : x.noise_scale();
  RMARL_ASSIGN_OR_RETURN(
      const std::vector<std::vector<double>> values,
      Rollout(o, info, *vec, policy, agents.config.env().action_space() == v1::CONTINUOUS, sigma));
  EvalResult r;
  r.scenario = info.name;
  r.episodes = o.episodes;
  r.lambda = env_options.reward_uncertainty.lambda;
  std::vector<std::string> names = info.metric_names;
  names.push_back("agents_true_return");
  if (info.num_adversaries() > 0) names.push_back("adversaries_true_return");
  r.metrics = Summarize(names, values);
  return r;
}

std::string EvalToJson(const EvalResult& r, const EvalOptions& o) {
  std::string out = absl::StrFormat(
      "{\"scenario\":\"%s\",\"episodes\":%d,\"lambda\":%g,\"seed\":%d,\"sample\":%s,"
      "\"agents_run\":\"%s\",\"adversaries_run\":\"%s\",\"metrics\":{",
      r.scenario, r.episodes, r.lambda, o.seed, o.sample ? "true" : "false", o.agents_run,
      o.adversaries_run.empty() ? o.agents_run : o.adversaries_run);
  for (size_t m = 0; m < r.metrics.size(); ++m) {
    absl::StrAppendFormat(&out, "%s\"%s\":{\"mean\":%.6g,\"ci95\":%.6g,\"std\":%.6g}", m ? "," : "",
                          r.metrics[m].name, r.metrics[m].mean, r.metrics[m].ci95,
                          r.metrics[m].stddev);
  }
  return out + "}}";
}

std::string EvalToTable(const EvalResult& r, const EvalOptions& o) {
  std::string out = absl::StrFormat(
      "%s, lambda %g, %d episodes (%s actions)\n  agents:      %s\n  adversaries: %s\n", r.scenario,
      r.lambda, r.episodes, o.sample ? "sampled" : "deterministic", o.agents_run,
      o.adversaries_run.empty() ? o.agents_run : o.adversaries_run);
  for (const MetricStat& m : r.metrics) {
    absl::StrAppendFormat(&out, "  %-28s %12.4f  +- %.4f (95%% CI)\n", m.name, m.mean, m.ci95);
  }
  return out;
}

}  // namespace rmarl::tools
