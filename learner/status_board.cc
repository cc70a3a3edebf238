#include "learner/status_board.h"

#include <algorithm>
#include <utility>

#include <cmath>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/status_macros.h"

namespace rmarl::learner {

StatusBoard::StatusBoard(const v1::ExperimentConfig& config, std::vector<bool> adversary,
                         std::vector<std::string> metric_names, size_t episode_window)
    : timeout_(absl::Seconds(config.learner().actor_timeout_s())),
      max_episodes_(config.limits().max_episodes_per_report()),
      max_actors_(static_cast<size_t>(config.limits().max_tracked_actors())),
      adversary_(std::move(adversary)),
      metric_names_(std::move(metric_names)),
      window_(episode_window) {}

absl::Status StatusBoard::Validate(const v1::EpisodeReport& r) const {
  if (r.actor_id() == 0) return absl::InvalidArgumentError("actor_id: must be > 0");
  if (r.episodes_size() > max_episodes_) {
    return absl::InvalidArgumentError(absl::StrCat("episodes: ", r.episodes_size(),
                                                   " in one report exceed "
                                                   "limits.max_episodes_per_report (",
                                                   max_episodes_, ")"));
  }
  if (r.weight_swap_latency_us_size() > kMaxLatenciesPerReport) {
    return absl::InvalidArgumentError(absl::StrCat("weight_swap_latency_us: ",
                                                   r.weight_swap_latency_us_size(),
                                                   " entries, at most ", kMaxLatenciesPerReport));
  }
  for (int e = 0; e < r.episodes_size(); ++e) {
    const v1::EpisodeSummary& s = r.episodes(e);
    if (s.true_return_size() != static_cast<int>(adversary_.size()) ||
        s.noisy_return_size() != static_cast<int>(adversary_.size())) {
      return absl::InvalidArgumentError(absl::StrCat(
          "episodes[", e, "].true_return: ", s.true_return_size(), " agents (noisy_return ",
          s.noisy_return_size(), "), this run has ", adversary_.size()));
    }
    for (int i = 0; i < s.true_return_size(); ++i) {
      if (!std::isfinite(s.true_return(i)) || !std::isfinite(s.noisy_return(i))) {
        return absl::InvalidArgumentError(
            absl::StrCat("episodes[", e, "].true_return[", i, "]: not finite"));
      }
    }
    for (const auto& [name, value] : s.metrics()) {
      if (std::find(metric_names_.begin(), metric_names_.end(), name) == metric_names_.end()) {
        // Only the scenario's names: they reach terminals and dashboards, and a map of
        // arbitrary keys would grow without bound.
        return absl::InvalidArgumentError(absl::StrCat(
            "episodes[", e, "].metrics: '", absl::CHexEscape(name.substr(0, 64)),
            "' is not a metric of this scenario (", absl::StrJoin(metric_names_, ", "), ")"));
      }
      if (!std::isfinite(value)) {
        return absl::InvalidArgumentError(
            absl::StrCat("episodes[", e, "].metrics[", name, "]: not finite"));
      }
    }
  }
  return absl::OkStatus();
}

bool StatusBoard::MakeRoom(absl::Time now) {
  if (actors_.size() < max_actors_) return true;
  // Expire the actor seen least recently among the dead ones.
  auto oldest = actors_.end();
  for (auto it = actors_.begin(); it != actors_.end(); ++it) {
    if (now - it->second.last_seen < timeout_) continue;  // Alive.
    if (oldest == actors_.end() || it->second.last_seen < oldest->second.last_seen) oldest = it;
  }
  if (oldest == actors_.end()) return false;
  actors_.erase(oldest);
  return true;
}

absl::Status StatusBoard::Report(const v1::EpisodeReport& r) {
  RMARL_RETURN_IF_ERROR(Validate(r));
  absl::MutexLock lock(&mu_);
  if (actors_.find(r.actor_id()) == actors_.end() && !MakeRoom(absl::Now())) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "actor_id: ", max_actors_, " live actors are tracked (limits.max_tracked_actors)"));
  }
  Actor& a = actors_[r.actor_id()];
  if (a.incarnation != r.incarnation()) {
    a = Actor{};
    a.incarnation = r.incarnation();
  }
  a.last_seen = absl::Now();
  a.env_steps = r.env_steps();
  a.policy_version = r.policy_version();
  a.episodes += static_cast<uint64_t>(r.episodes_size());
  for (const v1::EpisodeSummary& s : r.episodes()) {
    recent_.push_back(s);
    if (recent_.size() > window_) recent_.pop_front();
  }
  episodes_ += static_cast<uint64_t>(r.episodes_size());
  for (int64_t l : r.weight_swap_latency_us()) {
    latencies_.push_back(l);
    if (latencies_.size() > 1000) latencies_.pop_front();
  }
  return absl::OkStatus();
}

void StatusBoard::SawActor(uint64_t actor_id) {
  if (actor_id == 0) return;
  absl::MutexLock lock(&mu_);
  auto it = actors_.find(actor_id);
  if (it != actors_.end()) it->second.last_seen = absl::Now();
}

uint64_t StatusBoard::episodes() const {
  absl::MutexLock lock(&mu_);
  return episodes_;
}

void StatusBoard::Fill(uint64_t version, v1::TrainingStatus* status) const {
  absl::MutexLock lock(&mu_);
  const absl::Time now = absl::Now();
  int live = 0;
  for (const auto& [id, a] : actors_) {
    v1::ActorStatus* s = status->add_actors();
    s->set_actor_id(id);
    s->set_last_seen_unix_ms(absl::ToUnixMillis(a.last_seen));
    s->set_alive(now - a.last_seen < timeout_);
    s->set_policy_version(a.policy_version);
    s->set_policy_lag(version > a.policy_version ? version - a.policy_version : 0);
    s->set_env_steps(a.env_steps);
    s->set_episodes(a.episodes);
    live += s->alive() ? 1 : 0;
  }
  status->set_live_actors(live);
  for (bool team_is_adversary : {false, true}) {
    if (std::find(adversary_.begin(), adversary_.end(), team_is_adversary) == adversary_.end())
      continue;
    v1::TeamStatus* t = status->add_teams();
    t->set_team(team_is_adversary ? "adversaries" : "agents");
    double true_sum = 0, noisy_sum = 0;
    std::map<std::string, double> metrics;
    for (const v1::EpisodeSummary& e : recent_) {
      for (size_t i = 0; i < adversary_.size(); ++i) {
        if (adversary_[i] != team_is_adversary) continue;
        true_sum += e.true_return(static_cast<int>(i));
        noisy_sum += e.noisy_return(static_cast<int>(i));
      }
      if (!team_is_adversary) {
        for (const auto& [name, value] : e.metrics()) metrics[name] += value;
      }
    }
    const double n = std::max<size_t>(recent_.size(), 1);
    t->set_episodes(static_cast<int64_t>(recent_.size()));
    t->set_mean_true_return(true_sum / n);
    t->set_mean_noisy_return(noisy_sum / n);
    for (const auto& [name, value] : metrics) (*t->mutable_metrics())[name] = value / n;
  }
  if (!latencies_.empty()) {
    std::vector<int64_t> sorted(latencies_.begin(), latencies_.end());
    std::sort(sorted.begin(), sorted.end());
    auto at = [&](double q) {
      return sorted[std::min(sorted.size() - 1, static_cast<size_t>(q * sorted.size()))];
    };
    status->set_weight_swap_latency_p50_us(at(0.5));
    status->set_weight_swap_latency_p99_us(at(0.99));
    status->set_weight_swaps(static_cast<int64_t>(sorted.size()));
  }
}

}  // namespace rmarl::learner
