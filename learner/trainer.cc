#include "learner/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "base/file_util.h"
#include "codec/chunk_builder.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "learner/policy_writer.h"
#include "learner/progress_meter.h"
#include "base/logging.h"
#include "base/status_macros.h"
#include "replay/server.h"

namespace rmarl::learner {

struct Trainer::Window {
  int64_t episodes = 0;
  double agents_true = 0, agents_noisy = 0, adversaries_true = 0, adversaries_noisy = 0;
  std::vector<double> metrics;
};

absl::StatusOr<std::unique_ptr<Trainer>> Trainer::Create(TrainerOptions options) {
  RMARL_RETURN_IF_ERROR(ValidateExperimentConfig(options.config));
  if (options.num_envs < 1) return absl::InvalidArgumentError("--envs: must be >= 1");
  if (options.max_episodes < 1) return absl::InvalidArgumentError("--episodes: must be >= 1");
  if (options.log_every_episodes < 1)
    return absl::InvalidArgumentError("--log_every: must be >= 1");
  if (options.diagnose_every_episodes < 0)
    return absl::InvalidArgumentError("--diagnose_every: must be >= 0");
  auto trainer = std::unique_ptr<Trainer>(new Trainer(std::move(options)));
  RMARL_RETURN_IF_ERROR(trainer->Init());
  return trainer;
}

Trainer::Trainer(TrainerOptions options)
    : options_(std::move(options)),
      act_generator_(at::make_generator<at::CPUGeneratorImpl>(options_.config.seed() * 7919 + 17)),
      act_gaussian_(
          at::make_generator<at::CPUGeneratorImpl>(options_.config.seed() * 104729 + 31)) {
  act_noise_ = models::UniformNoise(act_generator_);
}

Trainer::~Trainer() = default;

absl::Status Trainer::Init() {
  const v1::ExperimentConfig& c = options_.config;
  const envs::EnvOptions env_options = EnvOptionsFor(c);
  RMARL_ASSIGN_OR_RETURN(
      vec_, envs::VectorEnv::Create(c.env().scenario(), options_.num_envs, c.seed(), env_options));
  // The trainer paces updates itself: the table's limiter never blocks.
  RMARL_ASSIGN_OR_RETURN(replay::TableOptions t, replay::TableOptionsFromConfig(c));
  t.max_chunk_transitions = std::min<int64_t>(t.capacity, std::max(options_.num_envs, 1));
  t.rate_limiter.samples_per_insert = 1.0;
  t.rate_limiter.min_size_to_sample = 1;
  t.rate_limiter.error_buffer = 1e18;
  RMARL_ASSIGN_OR_RETURN(table_, replay::Table::Create(t));
  std::vector<int64_t> dims;
  std::vector<bool> adversary;
  for (const envs::AgentInfo& a : vec_->info().agents) {
    dims.push_back(a.obs_dim);
    adversary.push_back(a.adversary);
  }
  RMARL_ASSIGN_OR_RETURN(algo_,
                         MultiAgentDdpg::Create(DdpgOptions::FromConfig(c, dims, adversary)));
  losses_ = std::make_unique<LossWindow>(vec_->num_agents());
  const int k = options_.num_envs;
  for (const envs::AgentInfo& a : vec_->info().agents) {
    obs_.emplace_back(static_cast<size_t>(k) * a.obs_dim);
    actions_.emplace_back(static_cast<size_t>(k) * a.action_dim);
  }
  done_.assign(k, 0.0f);
  time_limit_.assign(k, 0.0f);
  const int64_t batch = c.algorithm().batch_size();
  for (int i = 0; i < RoundBatches(c); ++i) {
    std::vector<std::vector<float>> cols;
    for (const ColumnSpec& s : table_->columns())
      cols.emplace_back(static_cast<size_t>(batch) * s.width);
    batch_buffers_.push_back(std::move(cols));
  }
  if (options_.diagnose_every_episodes > 0) {
    RMARL_ASSIGN_OR_RETURN(probe_, TrainingProbe::Create(c, options_.diagnose_games));
  }
  return options_.run_dir.empty() ? absl::OkStatus() : OpenRunDir();
}

// The run directory: the complete config, and the metrics files with their header.
absl::Status Trainer::OpenRunDir() {
  const v1::ExperimentConfig& c = options_.config;
  std::error_code ec;
  std::filesystem::create_directories(options_.run_dir, ec);
  if (ec)
    return absl::InternalError(absl::StrCat("--run_dir: ", options_.run_dir, ": ", ec.message()));
  RMARL_RETURN_IF_ERROR(
      WriteFileAtomically(options_.run_dir + "/config.textproto", ConfigToText(c)));
  RMARL_ASSIGN_OR_RETURN(metrics_, obs::MetricsLog::Open(options_.run_dir,
                                                       TrainingMetricColumns(vec_->info().metric_names,
                                                                             vec_->num_agents())));
  if (probe_ != nullptr) {
    const std::string path = options_.run_dir + "/diagnostics.csv";
    diagnostics_ = std::make_unique<std::ofstream>(path, std::ios::trunc);
    if (!*diagnostics_) return absl::InternalError(absl::StrCat(path, ": cannot be written"));
    *diagnostics_ << absl::StrJoin(ProbeColumnNames(vec_->num_agents()), ",") << "\n";
  }
  return absl::OkStatus();
}

absl::Status Trainer::Diagnose(const TrainerResult& r) {
  RMARL_ASSIGN_OR_RETURN(const std::vector<ProbeStats> stats, probe_->Run(*algo_, r.env_steps));
  if (diagnostics_ == nullptr) return absl::OkStatus();
  std::string row = absl::StrCat(r.episodes, ",", r.env_steps, ",", r.updates);
  for (const ProbeStats& s : stats) {
    for (double v : {s.q_mean, s.td_true_mse, s.td_trained_mse, s.target_var, s.overestimation,
                     s.overestimation_t0, s.target_reward_r2, s.reward_model_r2,
                     s.policy_entropy}) {
      absl::StrAppendFormat(&row, ",%.6g", v);
    }
  }
  *diagnostics_ << row << "\n" << std::flush;
  if (!*diagnostics_) {
    return absl::InternalError(absl::StrCat(options_.run_dir, "/diagnostics.csv: write failed"));
  }
  return absl::OkStatus();
}

void Trainer::Act(int64_t env_steps) {
  torch::InferenceMode guard;
  const v1::ExplorationConfig& e = options_.config.algorithm().exploration();
  const double sigma = models::NoiseScaleAt(e.noise_scale(), e.final_noise_scale(),
                                            e.decay_env_steps(), env_steps);
  const bool box = options_.config.env().action_space() == v1::CONTINUOUS;
  for (int i = 0; i < vec_->num_agents(); ++i) {
    const absl::Span<const float> o = vec_->obs(i);
    std::copy(o.begin(), o.end(), obs_[i].begin());
    const int64_t dim = vec_->info().agents[i].obs_dim;
    const torch::Tensor x = torch::from_blob(obs_[i].data(), {options_.num_envs, dim});
    const models::ActionSpec spec{box ? models::ActionKind::kBox : models::ActionKind::kCategorical,
                                  vec_->info().agents[i].part_dims()};
    const torch::Tensor a = models::ExploringAction(algo_->actor(i)->forward(x), spec, act_noise_,
                                                    act_gaussian_, sigma)
                                .contiguous();
    std::memcpy(actions_[i].data(), a.data_ptr<float>(), actions_[i].size() * sizeof(float));
  }
}

absl::Status Trainer::StoreStep() {
  const int k = options_.num_envs;
  for (int e = 0; e < k; ++e) {
    done_[e] = vec_->dones()[e];
    time_limit_[e] = vec_->time_limits()[e];
  }
  // The oracle diagnostic stores the true reward (of the teams algorithm.oracle_team names):
  // their critic targets then use R.
  StepColumns step(vec_->num_agents());
  for (int i = 0; i < vec_->num_agents(); ++i) {
    const bool oracle =
        StoresTrueReward(options_.config.algorithm(), vec_->info().agents[i].adversary);
    step.obs[i] = obs_[i].data();
    step.action[i] = actions_[i].data();
    step.reward[i] = (oracle ? vec_->rewards(i) : vec_->noisy_rewards(i)).data();
    step.next_obs[i] = vec_->next_obs(i).data();
  }
  step.done = done_.data();
  step.time_limit = time_limit_.data();
  ColumnsView view;
  view.rows = k;
  for (const float* c : step.InWireOrder()) {
    view.columns.push_back(reinterpret_cast<const char*>(c));
  }
  return table_->Insert({0, 1, sequence_++}, false, view, absl::Now() + absl::Seconds(10)).status();
}

absl::Status Trainer::UpdateRound() {
  const int64_t b = options_.config.algorithm().batch_size();
  const int n = static_cast<int>(batch_buffers_.size());  // RoundBatches: agents x critic steps.
  const std::vector<ColumnSpec>& cols = table_->columns();
  std::vector<Batch> batches(n);
  // Each agent draws its own batch for each critic step, as openai/maddpg draws one per agent.
  for (int k = 0; k < n; ++k) {
    std::vector<char*> dest;
    std::vector<float*> columns;
    for (auto& c : batch_buffers_[k]) {
      dest.push_back(reinterpret_cast<char*>(c.data()));
      columns.push_back(c.data());
    }
    RMARL_RETURN_IF_ERROR(table_->Sample(b, absl::Now() + absl::Seconds(10), dest).status());
    batches[k] = BatchFromColumns(cols, b, columns);
  }
  losses_->Add(algo_->Update(batches));
  return absl::OkStatus();
}

absl::Status Trainer::Log(const Window& w, const TrainerResult& r, double elapsed) {
  const double steps_per_s = r.env_steps / std::max(elapsed, 1e-9);
  const double updates_per_s = r.updates / std::max(elapsed, 1e-9);
  const double eta =
      (options_.max_episodes - r.episodes) * (elapsed / std::max<int64_t>(r.episodes, 1));
  const double n = std::max<int64_t>(w.episodes, 1);
  std::string line = absl::StrFormat(
      "ep %d/%d | %d steps | %.0f steps/s | %.1f upd/s | agents true %.2f noisy %.2f", r.episodes,
      options_.max_episodes, r.env_steps, steps_per_s, updates_per_s, w.agents_true / n,
      w.agents_noisy / n);
  if (vec_->info().num_adversaries() > 0) {
    absl::StrAppendFormat(&line, " | adversaries true %.2f noisy %.2f", w.adversaries_true / n,
                          w.adversaries_noisy / n);
  }
  absl::StrAppendFormat(&line, " | ETA %dm%02ds", static_cast<int64_t>(eta) / 60,
                        static_cast<int64_t>(eta) % 60);
  GetLogger("learner")->info("{}", line);
  if (metrics_ == nullptr) return absl::OkStatus();
  std::vector<double> row = {static_cast<double>(r.episodes), static_cast<double>(r.env_steps),
                             static_cast<double>(r.updates), elapsed, steps_per_s, updates_per_s,
                             w.agents_true / n, w.agents_noisy / n, w.adversaries_true / n,
                             w.adversaries_noisy / n};
  for (double m : w.metrics) row.push_back(m / n);
  google::protobuf::RepeatedPtrField<v1::AgentLosses> losses;
  losses_->Fill(&losses);
  for (double l : LossColumnValues(losses, vec_->num_agents())) row.push_back(l);
  return metrics_->Append(r.env_steps, row);
}

absl::StatusOr<TrainerResult> Trainer::Run() {
  const v1::ExperimentConfig& c = options_.config;
  const auto start = std::chrono::steady_clock::now();
  TrainerResult r;
  Window w;
  w.metrics.assign(vec_->info().metric_names.size(), 0.0);
  const int64_t every = c.algorithm().update_every_env_steps();
  while (r.episodes < options_.max_episodes && !(options_.stop && options_.stop->load())) {
    Act(r.env_steps);
    std::vector<absl::Span<const float>> spans(actions_.begin(), actions_.end());
    RMARL_RETURN_IF_ERROR(vec_->Step(spans));
    RMARL_RETURN_IF_ERROR(StoreStep());
    r.env_steps += options_.num_envs;
    for (; update_ticks_ < r.env_steps / every; ++update_ticks_) {
      if (table_->size() < c.algorithm().learning_starts()) continue;
      RMARL_RETURN_IF_ERROR(UpdateRound());
      ++r.updates;
    }
    for (const envs::EpisodeSummary& e : vec_->TakeFinishedEpisodes()) {
      for (int i = 0; i < vec_->num_agents(); ++i) {
        const bool adv = vec_->info().agents[i].adversary;
        (adv ? w.adversaries_true : w.agents_true) += e.true_return[i];
        (adv ? w.adversaries_noisy : w.agents_noisy) += e.noisy_return[i];
      }
      for (size_t m = 0; m < e.metrics.size(); ++m) w.metrics[m] += e.metrics[m];
      ++w.episodes;
      ++r.episodes;
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (r.episodes % options_.log_every_episodes == 0) {
        r.last_agents_true_return = w.agents_true / std::max<int64_t>(w.episodes, 1);
        RMARL_RETURN_IF_ERROR(Log(w, r, elapsed));
        w = Window();
        w.metrics.assign(vec_->info().metric_names.size(), 0.0);
      }
      if (probe_ != nullptr && r.episodes % options_.diagnose_every_episodes == 0) {
        RMARL_RETURN_IF_ERROR(Diagnose(r));
      }
      if (!options_.run_dir.empty() && r.episodes % options_.checkpoint_every_episodes == 0) {
        RMARL_RETURN_IF_ERROR(SaveRun(r));
      }
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!options_.run_dir.empty()) RMARL_RETURN_IF_ERROR(SaveRun(r));
  return r;
}

// The training state (algorithm.ckpt, never committed) and the policy export beside it.
absl::Status Trainer::SaveRun(const TrainerResult& r) {
  RMARL_RETURN_IF_ERROR(algo_->Save(options_.run_dir + "/algorithm.ckpt"));
  return WritePolicyExport(*algo_, options_.config, vec_->info(),
                           static_cast<uint64_t>(r.env_steps), "rmarl-train", options_.run_dir);
}

}  // namespace rmarl::learner
