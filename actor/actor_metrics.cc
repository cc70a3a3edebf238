#include "actor/actor_metrics.h"

#include "absl/strings/str_cat.h"

namespace rmarl::actor {

std::string ActorMetricsText(const ActorCounters& c, const ActorSnapshot& s) {
  obs::Exposition e;
  const obs::Labels a = {{"actor", absl::StrCat(s.actor_id)}};
  e.Counter("rmarl_actor_env_steps_total", "Env steps (transitions) this actor produced",
            c.env_steps.load(), a);
  e.Counter("rmarl_actor_episodes_total", "Episodes this actor finished", c.episodes.load(), a);
  e.Counter("rmarl_actor_weight_swaps_total", "Policy weights swapped in", c.weight_swaps.load(),
            a);
  e.Counter("rmarl_actor_backpressure_waits_total",
            "Chunk writes that waited for the replay server (rate limiter or unacked chunks)",
            c.backpressure_waits.load(), a);
  e.Gauge("rmarl_actor_envs", "Games this actor steps together", s.num_envs, a);
  const uint64_t version = c.policy_version.load();
  e.Gauge("rmarl_actor_policy_version", "Weights version the actor acts with", version, a);
  e.Gauge("rmarl_actor_latest_weights_version", "Newest weights version received from the learner",
          s.latest_version, a);
  e.Gauge("rmarl_actor_policy_lag", "Received versions not yet swapped in",
          s.latest_version > version ? s.latest_version - version : 0, a);
  e.Gauge("rmarl_actor_weights_connected", "1 while the weight stream to the learner is open",
          s.weights_connected, a);
  e.Gauge("rmarl_actor_replay_connected", "1 while the insert stream to the replay server is open",
          s.writer.connected, a);
  e.Gauge("rmarl_actor_unacked_chunks", "Chunks sent and not yet acked", s.writer.unacked, a);
  e.Counter("rmarl_actor_chunks_acked_total", "Chunks the replay server acked",
            s.writer.chunks_acked, a);
  e.Counter("rmarl_actor_transitions_acked_total", "Transitions the replay server acked",
            s.writer.transitions_acked, a);
  e.Counter("rmarl_actor_chunks_resent_total", "Chunks sent more than once", s.writer.resent, a);
  e.Counter("rmarl_actor_duplicate_acks_total", "Chunks the server already held",
            s.writer.duplicates, a);
  e.Counter("rmarl_actor_replay_reconnects_total", "Insert streams opened after the first",
            s.writer.reconnects, a);
  e.Counter("rmarl_actor_gaps_accepted_total", "Sequence gaps the replay server accepted",
            s.writer.gaps_accepted, a);
  e.Hist("rmarl_actor_step_seconds", "One batched step of every game (policy and env)",
         c.step_seconds.snapshot(), a);
  e.Hist("rmarl_actor_chunk_transitions", "Transitions per chunk written",
         c.chunk_transitions.snapshot(), a);
  return e.Text();
}

}  // namespace rmarl::actor
