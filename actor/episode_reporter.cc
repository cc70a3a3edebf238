#include "actor/episode_reporter.h"

#include <algorithm>
#include <utility>

#include "base/logging.h"
#include "grpcpp/client_context.h"

namespace rmarl::actor {

EpisodeReporter::EpisodeReporter(std::string learner_address, uint64_t actor_id,
                                 uint64_t incarnation, absl::Duration interval, size_t max_pending,
                                 size_t max_per_report, RpcOptions rpc)
    : address_(std::move(learner_address)),
      actor_id_(actor_id),
      incarnation_(incarnation),
      interval_(interval),
      max_pending_(max_pending),
      max_per_report_(std::max<size_t>(1, max_per_report)),
      rpc_(rpc) {
  thread_ = std::thread([this] { Run(); });
}

EpisodeReporter::~EpisodeReporter() {
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
  }
  thread_.join();
}

void EpisodeReporter::Add(v1::EpisodeSummary episode) {
  absl::MutexLock lock(&mu_);
  pending_.push_back(std::move(episode));
  while (pending_.size() > max_pending_) {
    pending_.pop_front();
    ++dropped_;
  }
}

void EpisodeReporter::SetProgress(uint64_t env_steps, uint64_t policy_version) {
  absl::MutexLock lock(&mu_);
  env_steps_ = env_steps;
  policy_version_ = policy_version;
}

void EpisodeReporter::AddSwapLatency(int64_t microseconds) {
  absl::MutexLock lock(&mu_);
  if (latencies_.size() < 10'000) latencies_.push_back(microseconds);
}

uint64_t EpisodeReporter::dropped() const {
  absl::MutexLock lock(&mu_);
  return dropped_;
}

uint64_t EpisodeReporter::sent() const {
  absl::MutexLock lock(&mu_);
  return sent_;
}

bool EpisodeReporter::SendOnce(v1::LearnerService::Stub& stub) {
  v1::EpisodeReport report;
  report.set_actor_id(actor_id_);
  report.set_incarnation(incarnation_);
  size_t taken = 0;
  {
    absl::MutexLock lock(&mu_);
    report.set_env_steps(env_steps_);
    report.set_policy_version(policy_version_);
    for (; taken < pending_.size() && taken < max_per_report_; ++taken) {
      *report.add_episodes() = pending_[taken];
    }
    for (int64_t l : latencies_) report.add_weight_swap_latency_us(l);
  }
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(2)));
  v1::EpisodeReportAck ack;
  const grpc::Status status = stub.ReportEpisodes(&context, report, &ack);
  if (!status.ok()) {
    GetLogger("actor")->debug("episode report to {} failed: {}", address_, status.error_message());
    return false;
  }
  absl::MutexLock lock(&mu_);
  // Episodes added meanwhile went to the back; the ones sent are still the first `taken`.
  for (size_t k = 0; k < taken && !pending_.empty(); ++k) pending_.pop_front();
  latencies_.erase(latencies_.begin(),
                   latencies_.begin() +
                       std::min<size_t>(latencies_.size(), report.weight_swap_latency_us_size()));
  sent_ += taken;
  return true;
}

bool EpisodeReporter::HasPending() const {
  absl::MutexLock lock(&mu_);
  return !pending_.empty();
}

void EpisodeReporter::Run() {
  std::shared_ptr<grpc::Channel> channel = MakeChannel(address_, rpc_);
  auto stub = v1::LearnerService::NewStub(channel);
  // Reports hold at most max_per_report_ episodes: games that finish more than that per
  // interval are sent in several reports back to back, and so is what is left at the stop,
  // while the learner answers (bounded: a failed report ends the round).
  constexpr int kMaxReportsInARow = 64;
  for (;;) {
    // Between reports, watching the channel: a plain sleep would stall its reconnection
    // after a failure (and leave its keepalive pings' acks unread).
    auto stopped = [this] {
      absl::MutexLock lock(&mu_);
      return stop_;
    };
    SleepWatchingChannel(*channel, absl::Now() + interval_, stopped);
    if (stopped()) break;
    for (int k = 0; k < kMaxReportsInARow && SendOnce(*stub) && HasPending(); ++k) {
    }
  }
  for (int k = 0; k < kMaxReportsInARow && SendOnce(*stub) && HasPending(); ++k) {
  }
}

}  // namespace rmarl::actor
