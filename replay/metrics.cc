#include "replay/metrics.h"

#include "absl/strings/str_cat.h"
#include "obs/prometheus.h"

namespace rmarl::replay {

std::string ReplayMetricsText(const v1::ReplayInfo& info, const ReplayServiceImpl& service) {
  obs::Exposition e;
  e.Gauge("rmarl_replay_size", "Transitions in the table", info.size());
  e.Gauge("rmarl_replay_capacity", "The table's capacity (transitions)", info.capacity());
  e.Counter("rmarl_replay_inserts_total", "Transitions inserted", info.total_inserts());
  e.Counter("rmarl_replay_sampled_total", "Transitions handed out by Sample", info.total_sampled());
  e.Counter("rmarl_replay_evictions_total", "Transitions evicted (FIFO)", info.evictions());
  e.Counter("rmarl_replay_rejected_chunks_total", "Chunks refused (bad schema, values, gaps)",
            info.rejected_chunks());
  e.Counter("rmarl_replay_duplicate_chunks_total", "Chunks resent and dropped as duplicates",
            info.duplicate_chunks());
  e.Counter("rmarl_replay_expired_actors_total", "Sequence entries dropped after expiry",
            info.expired_actors());
  e.Gauge("rmarl_replay_uptime_seconds", "Seconds since the server started", info.uptime_ms() / 1e3);
  e.Counter("rmarl_replay_unauthenticated_calls_total", "Calls refused: no or unknown credential",
            info.unauthenticated_calls());
  e.Counter("rmarl_replay_permission_denied_calls_total",
            "Calls refused: a role that may not call the method", info.permission_denied_calls());
  const v1::RateLimiterInfo& l = info.rate_limiter();
  e.Gauge("rmarl_replay_limiter_samples_per_insert", "Rate limiter: target samples per insert",
          l.samples_per_insert());
  e.Gauge("rmarl_replay_limiter_diff", "Rate limiter: inserts x samples_per_insert - samples",
          l.current_diff());
  e.Gauge("rmarl_replay_limiter_min_diff", "Rate limiter: lower bound of the diff", l.min_diff());
  e.Gauge("rmarl_replay_limiter_max_diff", "Rate limiter: upper bound of the diff", l.max_diff());
  e.Counter("rmarl_replay_limiter_insert_blocked_seconds_total", "Time inserts waited",
            l.insert_blocked_ns() / 1e9);
  e.Counter("rmarl_replay_limiter_sample_blocked_seconds_total", "Time samples waited",
            l.sample_blocked_ns() / 1e9);
  e.Gauge("rmarl_replay_limiter_inserts_waiting", "Insert calls blocked now", l.inserts_waiting());
  e.Gauge("rmarl_replay_limiter_samples_waiting", "Sample calls blocked now", l.samples_waiting());
  e.Counter("rmarl_replay_limiter_insert_timeouts_total", "Inserts held past their timeout",
            l.insert_timeouts());
  e.Counter("rmarl_replay_limiter_sample_timeouts_total", "Samples held past their timeout",
            l.sample_timeouts());
  e.Gauge("rmarl_replay_last_checkpoint_transitions", "Transitions in the last checkpoint",
          info.last_checkpoint().transitions());
  e.Gauge("rmarl_replay_last_checkpoint_bytes", "Bytes of the last checkpoint",
          info.last_checkpoint().bytes());
  e.Gauge("rmarl_replay_actors", "Actors in the sequence table", info.actors_size());
  e.Gauge("rmarl_replay_open_sample_streams", "Sample streams open now",
          service.open_sample_streams());
  e.Gauge("rmarl_replay_open_insert_streams", "Insert streams open now",
          service.open_insert_streams());
  e.Hist("rmarl_replay_sample_batch_seconds",
         "Wait for each batch a Sample stream sends (the rate limiter's included)",
         service.sample_batch_seconds().snapshot());
  e.Hist("rmarl_replay_chunk_transitions", "Transitions per inserted chunk",
         service.chunk_transitions().snapshot());
  return e.Text();
}

}  // namespace rmarl::replay
