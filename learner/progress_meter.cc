#include "learner/progress_meter.h"

#include "learner/update_stats.h"

#include <algorithm>
#include <limits>

#include "absl/strings/str_format.h"

namespace rmarl::learner {

ProgressMeter::ProgressMeter(absl::Duration window, absl::Duration spacing)
    : window_(window), spacing_(spacing) {}

void ProgressMeter::Sample(absl::Time now, uint64_t updates, uint64_t env_steps) {
  absl::MutexLock lock(&mu_);
  if (!points_.empty() && now - points_.back().t < spacing_) return;
  points_.push_back({now, updates, env_steps});
  // Keep one point at or before the window's start, so the rates span the whole window.
  while (points_.size() > 2 && now - points_[1].t >= window_) points_.pop_front();
}

std::optional<Rates> ProgressMeter::rates() const {
  absl::MutexLock lock(&mu_);
  if (points_.size() < 2) return std::nullopt;
  const Point& a = points_.front();
  const Point& b = points_.back();
  const double dt = std::max(1e-9, absl::ToDoubleSeconds(b.t - a.t));
  return Rates{static_cast<double>(b.updates - a.updates) / dt,
               static_cast<double>(b.env_steps - a.env_steps) / dt};
}

std::string ProgressLine(uint64_t updates, uint64_t env_steps, uint64_t max_env_steps,
                         uint64_t version, const Rates& rates, const v1::TrainingStatus& board) {
  std::string line = absl::StrFormat(
      "%d updates | %d/%d env steps | %.1f upd/s | %.0f steps/s | version %d | actors %d live "
      "of %d",
      updates, env_steps, max_env_steps, rates.updates_per_s, rates.env_steps_per_s, version,
      board.live_actors(), board.actors_size());
  for (const v1::TeamStatus& t : board.teams()) {
    absl::StrAppendFormat(&line, " | %s true %.2f noisy %.2f", t.team(), t.mean_true_return(),
                          t.mean_noisy_return());
  }
  return line;
}

std::vector<obs::MetricColumn> TrainingMetricColumns(const std::vector<std::string>& metric_names,
                                                     int num_agents) {
  std::vector<obs::MetricColumn> columns = {
      {"episodes", -1},           {"env_steps", -1},
      {"updates", -1},            {"wall_s", 3},
      {"env_steps_per_s", 1},     {"updates_per_s", 3},
      {"agents_true_return", 6},  {"agents_noisy_return", 6},
      {"adversaries_true_return", 6}, {"adversaries_noisy_return", 6}};
  for (const std::string& m : metric_names) columns.push_back({m, 6});
  for (const std::string& l : LossColumnNames(num_agents)) columns.push_back({l, 6});
  return columns;
}

std::vector<double> TrainingMetricRow(const v1::TrainingStatus& board, double wall_s,
                                      const Rates& rates,
                                      const std::vector<std::string>& metric_names,
                                      int num_agents) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  uint64_t episodes = 0;
  for (const v1::ActorStatus& a : board.actors()) episodes += a.episodes();
  std::vector<double> row = {static_cast<double>(episodes), static_cast<double>(board.env_steps()),
                             static_cast<double>(board.updates()), wall_s, rates.env_steps_per_s,
                             rates.updates_per_s, nan, nan, nan, nan};
  const v1::TeamStatus* agents = nullptr;
  for (const v1::TeamStatus& t : board.teams()) {
    if (t.episodes() == 0) continue;
    const int k = t.team() == "adversaries" ? 8 : 6;
    row[k] = t.mean_true_return();
    row[k + 1] = t.mean_noisy_return();
    if (t.team() == "agents") agents = &t;
  }
  for (const std::string& m : metric_names) {
    double v = nan;
    if (agents != nullptr) {
      const auto it = agents->metrics().find(m);
      if (it != agents->metrics().end()) v = it->second;
    }
    row.push_back(v);
  }
  for (double l : LossColumnValues(board.losses(), num_agents)) row.push_back(l);
  return row;
}

}  // namespace rmarl::learner
