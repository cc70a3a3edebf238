#include "learner/progress_meter.h"

#include <algorithm>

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

}  // namespace rmarl::learner
