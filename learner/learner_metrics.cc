#include "learner/learner_metrics.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "google/protobuf/util/json_util.h"

namespace rmarl::learner {
namespace {

std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  return obs::FormatValue(v);
}

}  // namespace

std::string LearnerMetricsText(const v1::TrainingStatus& s, const LearnerHistograms& h) {
  obs::Exposition e;
  e.Counter("rmarl_learner_updates_total", "Update rounds applied", s.updates());
  e.Counter("rmarl_learner_env_steps_total", "Env steps in the replay server (transitions inserted)",
            s.env_steps());
  e.Gauge("rmarl_learner_max_env_steps", "The run ends at this many env steps", s.max_env_steps());
  e.Gauge("rmarl_learner_updates_per_second", "Updates per second over the last 10 s",
          s.updates_per_s());
  e.Gauge("rmarl_learner_env_steps_per_second", "Env steps per second over the last 10 s",
          s.env_steps_per_s());
  e.Gauge("rmarl_learner_weights_version", "Latest published weights version", s.weights_version());
  e.Gauge("rmarl_learner_uptime_seconds", "Seconds since the learner started", s.uptime_ms() / 1e3);
  e.Gauge("rmarl_learner_healthy", "1 when healthy (see rmarlctl health), else 0", s.healthy());
  e.Gauge("rmarl_learner_finished", "1 once max_env_steps is reached", s.finished());
  e.Counter("rmarl_learner_bad_updates_total", "Updates with a non-finite loss", s.bad_updates());
  e.Counter("rmarl_learner_checkpoint_failures_total", "Failed checkpoints",
            s.checkpoint_failures());
  e.Counter("rmarl_learner_unauthenticated_calls_total", "Calls refused: no or unknown credential",
            s.unauthenticated_calls());
  e.Counter("rmarl_learner_permission_denied_calls_total",
            "Calls refused: a role that may not call the method", s.permission_denied_calls());
  for (const v1::TeamStatus& t : s.teams()) {
    const obs::Labels team = {{"team", t.team()}};
    e.Gauge("rmarl_team_true_return", "Mean true team return over the recent episodes",
            t.episodes() > 0 ? t.mean_true_return() : std::nan(""), team);
    e.Gauge("rmarl_team_noisy_return",
            "Mean noisy team return (with the reward model error) over the recent episodes",
            t.episodes() > 0 ? t.mean_noisy_return() : std::nan(""), team);
    e.Gauge("rmarl_team_window_episodes", "Episodes in the recent window", t.episodes(), team);
    for (const auto& [metric, value] : t.metrics()) {
      e.Gauge("rmarl_team_metric", "The scenario's episode metric, mean over the recent episodes",
              value, {{"team", t.team()}, {"metric", metric}});
    }
  }
  for (const v1::AgentLosses& l : s.losses()) {
    const obs::Labels agent = {{"agent", absl::StrCat(l.agent())}};
    e.Gauge("rmarl_agent_critic_loss", "Critic loss (mean squared TD error), mean over the "
            "recent updates", l.critic_loss(), agent);
    e.Gauge("rmarl_agent_actor_loss", "Actor loss with the logits regularizer, mean over the "
            "recent updates", l.actor_loss(), agent);
    e.Gauge("rmarl_agent_q_mean", "Mean Q(x, a) over the batch, mean over the recent updates",
            l.q_mean(), agent);
    e.Gauge("rmarl_agent_nature_loss", "R-MADDPG nature-head loss (0 for other algorithms), "
            "mean over the recent updates", l.nature_loss(), agent);
  }
  e.Gauge("rmarl_learner_actors", "Actors the learner has heard from", s.actors_size());
  e.Gauge("rmarl_learner_actors_live", "Actors with a recent heartbeat", s.live_actors());
  const int64_t now_ms = absl::ToUnixMillis(absl::Now());
  int n = 0;
  for (const v1::ActorStatus& a : s.actors()) {
    if (n++ >= kMaxActorSeries) break;
    const obs::Labels actor = {{"actor", absl::StrCat(a.actor_id())}};
    e.Gauge("rmarl_learner_actor_alive", "1 while the actor's heartbeat is recent", a.alive(), actor);
    e.Gauge("rmarl_learner_actor_policy_lag", "Weights versions the actor is behind", a.policy_lag(),
            actor);
    e.Counter("rmarl_learner_actor_env_steps_total", "The actor's env steps", a.env_steps(), actor);
    e.Counter("rmarl_learner_actor_episodes_total", "The actor's finished episodes", a.episodes(), actor);
    e.Gauge("rmarl_learner_actor_last_seen_seconds", "Seconds since the actor's last report",
            a.last_seen_unix_ms() > 0 ? (now_ms - a.last_seen_unix_ms()) / 1e3 : std::nan(""),
            actor);
  }
  const v1::ReplayInfo& r = s.replay();
  e.Gauge("rmarl_learner_replay_size", "Replay size as the learner last saw it", r.size());
  e.Gauge("rmarl_learner_replay_reachable", "1 when the replay server answered Info",
          s.replay_error().empty());
  e.Hist("rmarl_learner_sample_seconds", "Latency of the Sample call that fetches one round",
         h.sample_seconds.snapshot());
  e.Hist("rmarl_learner_weight_swap_seconds",
         "Publication to the actor's swap, as the actors report it", h.weight_swap_seconds.snapshot());
  return e.Text();
}

void StatusHistory::Record(const v1::TrainingStatus& s) {
  std::string p = absl::StrFormat(
      "\"t\":%.3f,\"updates\":%d,\"env_steps\":%d,\"updates_per_s\":%s,\"env_steps_per_s\":%s,"
      "\"replay_size\":%d,\"limiter_diff\":%s,\"live_actors\":%d",
      absl::ToDoubleSeconds(absl::Now() - absl::UnixEpoch()), s.updates(), s.env_steps(),
      Num(s.updates_per_s()), Num(s.env_steps_per_s()), s.replay().size(),
      Num(s.replay().rate_limiter().current_diff()), s.live_actors());
  for (const v1::AgentLosses& l : s.losses()) {
    absl::StrAppend(&p, ",\"loss:agent", l.agent(), " critic\":", Num(l.critic_loss()),
                    ",\"loss:agent", l.agent(), " actor\":", Num(l.actor_loss()));
    if (l.nature_loss() != 0) {
      absl::StrAppend(&p, ",\"loss:agent", l.agent(), " nature\":", Num(l.nature_loss()));
    }
  }
  for (const v1::TeamStatus& t : s.teams()) {
    const bool any = t.episodes() > 0;
    absl::StrAppend(&p, ",\"", t.team(), "_true\":", any ? Num(t.mean_true_return()) : "null",
                    ",\"", t.team(), "_noisy\":", any ? Num(t.mean_noisy_return()) : "null");
    if (t.team() == "agents") {
      for (const auto& [m, v] : t.metrics()) absl::StrAppend(&p, ",\"metric:", m, "\":", Num(v));
    }
  }
  p += "}";
  absl::MutexLock lock(&mu_);
  ++recorded_;
  points_.emplace_back(recorded_, absl::StrCat("{\"n\":", recorded_, ",", p));
  while (points_.size() > capacity_) points_.pop_front();
}

std::string StatusHistory::Json(const v1::TrainingStatus& s, uint64_t after) const {
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  o.always_print_primitive_fields = true;
  std::string status;
  (void)google::protobuf::util::MessageToJsonString(s, &status, o);
  std::string out = absl::StrCat("{\"status\":", status, ",\"history\":[");
  absl::MutexLock lock(&mu_);
  bool first = true;
  for (const auto& [n, point] : points_) {
    if (n <= after) continue;
    if (!first) out += ",";
    out += point;
    first = false;
  }
  absl::StrAppend(&out, "],\"history_next\":", recorded_, "}");
  return out;
}

}  // namespace rmarl::learner
