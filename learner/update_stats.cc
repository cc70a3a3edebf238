#include "learner/update_stats.h"

#include <cmath>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"

namespace rmarl::learner {
namespace {

bool Usable(const std::vector<double>& v, int n) {
  if (static_cast<int>(v.size()) != n) return false;
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

constexpr const char* kStatNames[] = {"critic_loss", "actor_loss", "q_mean", "nature_loss"};

}  // namespace

LossWindow::LossWindow(int num_agents, int capacity)
    : num_agents_(num_agents), capacity_(capacity < 1 ? 1 : capacity) {}

void LossWindow::Add(const UpdateStats& stats) {
  const int n = num_agents_;
  if (!Usable(stats.critic_loss, n) || !Usable(stats.actor_loss, n) || !Usable(stats.q_mean, n) ||
      !Usable(stats.nature_loss, n)) {
    return;
  }
  absl::MutexLock lock(&mu_);
  window_.push_back(stats);
  while (static_cast<int>(window_.size()) > capacity_) window_.pop_front();
}

void LossWindow::Fill(google::protobuf::RepeatedPtrField<v1::AgentLosses>* out) const {
  out->Clear();
  absl::MutexLock lock(&mu_);
  if (window_.empty()) return;
  const double k = static_cast<double>(window_.size());
  for (int i = 0; i < num_agents_; ++i) {
    double critic = 0, actor = 0, q = 0, nature = 0;
    for (const UpdateStats& s : window_) {
      critic += s.critic_loss[i];
      actor += s.actor_loss[i];
      q += s.q_mean[i];
      nature += s.nature_loss[i];
    }
    v1::AgentLosses* a = out->Add();
    a->set_agent(i);
    a->set_critic_loss(critic / k);
    a->set_actor_loss(actor / k);
    a->set_q_mean(q / k);
    a->set_nature_loss(nature / k);
    a->set_updates(static_cast<int32_t>(window_.size()));
  }
}

std::vector<std::string> LossColumnNames(int num_agents) {
  std::vector<std::string> names;
  for (int i = 0; i < num_agents; ++i) {
    for (const char* stat : kStatNames) names.push_back(absl::StrCat("agent", i, "_", stat));
  }
  return names;
}

std::vector<double> LossColumnValues(
    const google::protobuf::RepeatedPtrField<v1::AgentLosses>& losses, int num_agents) {
  std::vector<double> row(4 * static_cast<size_t>(num_agents),
                          std::numeric_limits<double>::quiet_NaN());
  for (const v1::AgentLosses& a : losses) {
    if (a.agent() < 0 || a.agent() >= num_agents) continue;
    double* r = &row[4 * static_cast<size_t>(a.agent())];
    r[0] = a.critic_loss();
    r[1] = a.actor_loss();
    r[2] = a.q_mean();
    r[3] = a.nature_loss();
  }
  return row;
}

}  // namespace rmarl::learner
