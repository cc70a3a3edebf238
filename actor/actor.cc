#include "actor/actor.h"

#include <cstring>
#include <memory>
#include <vector>

#include "absl/random/random.h"
#include "absl/strings/str_cat.h"
#include "actor/episode_reporter.h"
#include "actor/policy.h"
#include "actor/weight_subscriber.h"
#include "base/backoff.h"
#include "codec/chunk_builder.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "base/logging.h"
#include "base/status_macros.h"
#include "base/rng.h"
#include "envs/vector_env.h"
#include "replay/client.h"

namespace rmarl::actor {
namespace {

int64_t NowMicros() { return absl::ToUnixMicros(absl::Now()); }

// The replay server's schema, waiting (with backoff) for it to answer.
absl::StatusOr<v1::Schema> ServerSchema(const ActorOptions& o) {
  replay::ReplayClient client(o.replay_address);
  Backoff backoff(absl::Milliseconds(100), absl::Seconds(2));
  const absl::Time give_up = absl::Now() + o.startup_timeout;
  for (;;) {
    absl::StatusOr<v1::ReplayInfo> info = client.Info(absl::Seconds(2));
    if (info.ok()) return info->schema();
    if (absl::Now() > give_up || (o.stop != nullptr && o.stop->load())) {
      return absl::UnavailableError(
          absl::StrCat("replay server at ", o.replay_address, " did not answer within ",
                       absl::FormatDuration(o.startup_timeout), ": ", info.status().message()));
    }
    absl::SleepFor(backoff.Next());
  }
}

}  // namespace

absl::StatusOr<ActorResult> RunActor(const ActorOptions& o) {
  auto log = GetLogger("actor");
  const v1::ExperimentConfig& c = o.config;
  const int k = o.num_envs > 0 ? o.num_envs : c.actors().envs_per_actor();
  const uint64_t seed = o.seed != 0 ? o.seed : DeriveSeed(c.seed(), 1000 + o.actor_id);
  const envs::EnvOptions env_options = EnvOptionsFor(c);
  RMARL_ASSIGN_OR_RETURN(std::unique_ptr<envs::VectorEnv> vec,
                         envs::VectorEnv::Create(c.env().scenario(), k, seed, env_options));
  const envs::ScenarioInfo& info = vec->info();
  const v1::Schema schema = SchemaOf(info);
  const int64_t steps_per_chunk = std::max<int64_t>(1, c.actors().chunk_transitions() / k);
  if (steps_per_chunk * k > c.replay().max_chunk_transitions()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--envs: ", k, " envs per step exceed replay.max_chunk_transitions ",
                     c.replay().max_chunk_transitions()));
  }

  RMARL_ASSIGN_OR_RETURN(v1::Schema server_schema, ServerSchema(o));
  if (absl::Status s = CheckSchema(server_schema, schema, "config.env (scenario schema)");
      !s.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("this actor's config does not match the replay server at ", o.replay_address,
                     ": ", s.message(), " (the server holds ", server_schema.scenario(), ")"));
  }

  PolicyOptions policy_options;
  for (const envs::AgentInfo& a : info.agents) policy_options.obs_dims.push_back(a.obs_dim);
  policy_options.hidden = c.algorithm().hidden_units();
  policy_options.glorot_init = c.algorithm().preset() != "robust-marl-pytorch";
  policy_options.seed = seed;
  Policy policy(policy_options);

  const uint64_t incarnation = absl::Uniform<uint64_t>(absl::BitGen(), 1, ~uint64_t{0});
  WriterOptions writer_options;
  writer_options.address = o.replay_address;
  writer_options.actor_id = o.actor_id;
  writer_options.incarnation = incarnation;
  writer_options.max_unacked_chunks = c.actors().max_unacked_chunks();
  writer_options.ack_timeout =
      std::max(absl::Seconds(30), 3 * absl::Milliseconds(c.replay().rate_limiter().timeout_ms()));
  Writer writer(writer_options);
  WeightSubscriber weights(o.learner_address, o.actor_id);
  EpisodeReporter reporter(o.learner_address, o.actor_id, incarnation);

  ActorResult r;
  // Latency is measured for swaps while running, not for the weights found at start-up.
  auto swap = [&](const std::shared_ptr<const v1::Weights>& w, bool measure = true) {
    if (w->version() <= policy.version()) return;  // Versions never go backwards.
    if (absl::Status s = policy.Load(*w); !s.ok()) {
      log->error("actor {}: keeping version {}: {}", o.actor_id, policy.version(),
                 std::string(s.message()));
      return;
    }
    ++r.weight_swaps;
    if (measure && w->published_unix_us() > 0) {
      const int64_t latency = NowMicros() - w->published_unix_us();
      reporter.AddSwapLatency(latency);
      if (latency > 100'000) {
        log->debug("actor {}: version {} swapped {} ms after its publication", o.actor_id,
                   w->version(), latency / 1000);
      }
    }
  };
  if (weights.WaitForFirst(o.first_weights_wait)) {
    swap(weights.Newer(0), /*measure=*/false);
  } else {
    log->warn(
        "actor {}: no weights from the learner at {} within {}; acting with initial "
        "weights (version 0) until they come",
        o.actor_id, o.learner_address, absl::FormatDuration(o.first_weights_wait));
  }
  log->info("actor {} (incarnation {:x}): {} x {} on replay {} / learner {}, policy version {}",
            o.actor_id, incarnation, k, info.name, o.replay_address, o.learner_address,
            policy.version());

  ChunkBuilder chunk(schema, k);
  const int n = info.num_agents();
  std::vector<std::vector<float>> obs(n), actions;
  std::vector<float> done(k), time_limit(k);
  absl::Status status;
  absl::Time last_backpressure_log = absl::InfinitePast();
  auto write = [&](uint64_t version) -> absl::Status {
    v1::TransitionChunk ch = chunk.Take(version);
    for (;;) {
      absl::Status s = writer.Write(&ch, absl::Now() + absl::Milliseconds(2));
      if (s.ok() || !absl::IsDeadlineExceeded(s)) return s;
      if (o.stop != nullptr && o.stop->load()) return absl::CancelledError("stopping");
      // Waiting for the replay server is between steps too: take new weights now.
      if (std::shared_ptr<const v1::Weights> w = weights.Newer(policy.version())) swap(w);
      if (absl::Now() - last_backpressure_log > absl::Seconds(10)) {
        log->info("actor {}: waiting for the replay server ({})", o.actor_id,
                  std::string(s.message()));
        last_backpressure_log = absl::Now();
      }
    }
  };
  while (!(o.stop != nullptr && o.stop->load()) &&
         (o.max_env_steps == 0 || static_cast<int64_t>(r.env_steps) < o.max_env_steps)) {
    if (weights.Newer(policy.version()) != nullptr) {
      // Every chunk holds transitions of one version: close the current one first. Writing it
      // may wait for the replay server, and swap meanwhile: ask again after.
      if (chunk.rows() > 0) {
        if (status = write(policy.version()); !status.ok()) break;
      }
      if (std::shared_ptr<const v1::Weights> w = weights.Newer(policy.version())) swap(w);
    }
    std::vector<absl::Span<const float>> obs_spans;
    for (int i = 0; i < n; ++i) {
      obs[i].assign(vec->obs(i).begin(), vec->obs(i).end());
      obs_spans.emplace_back(obs[i]);
    }
    policy.Act(obs_spans, k, &actions);
    std::vector<absl::Span<const float>> action_spans(actions.begin(), actions.end());
    if (status = vec->Step(action_spans); !status.ok()) break;
    StepColumns step(n);
    for (int i = 0; i < n; ++i) {
      step.obs[i] = obs[i].data();
      step.action[i] = actions[i].data();
      // The oracle diagnostic stores the true reward (algorithm.oracle_true_reward).
      step.reward[i] = (c.algorithm().oracle_true_reward() ? vec->rewards(i)
                                                           : vec->noisy_rewards(i))
                           .data();
      step.next_obs[i] = vec->next_obs(i).data();
    }
    for (int e = 0; e < k; ++e) {
      done[e] = vec->dones()[e];
      time_limit[e] = vec->time_limits()[e];
    }
    step.done = done.data();
    step.time_limit = time_limit.data();
    chunk.AppendStep(step);
    r.env_steps += k;
    for (const envs::EpisodeSummary& e : vec->TakeFinishedEpisodes()) {
      v1::EpisodeSummary s;
      s.set_policy_version(policy.version());
      s.set_steps(e.steps);
      for (double x : e.true_return) s.add_true_return(x);
      for (double x : e.noisy_return) s.add_noisy_return(x);
      for (size_t m = 0; m < e.metrics.size(); ++m) {
        (*s.mutable_metrics())[info.metric_names[m]] = e.metrics[m];
      }
      reporter.Add(std::move(s));
      ++r.episodes;
    }
    reporter.SetProgress(r.env_steps, policy.version());
    if (chunk.rows() >= steps_per_chunk * k) {
      if (status = write(policy.version()); !status.ok()) break;
    }
  }
  if (!status.ok() && !absl::IsCancelled(status)) return status;
  if (chunk.rows() > 0) {
    v1::TransitionChunk last = chunk.Take(policy.version());
    (void)writer.Write(&last, absl::Now() + o.flush_timeout);
  }
  const absl::Status flushed = writer.Flush(absl::Now() + o.flush_timeout);
  r.flushed = flushed.ok();
  if (!flushed.ok()) log->warn("actor {}: on exit: {}", o.actor_id, std::string(flushed.message()));
  r.writer = writer.stats();
  r.policy_version = policy.version();
  if (!flushed.ok() && !absl::IsDeadlineExceeded(flushed)) return flushed;
  return r;
}

}  // namespace rmarl::actor
