#include "rpc/channel.h"

#include <algorithm>
#include <limits>

#include "grpc/grpc.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/resource_quota.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"

namespace rmarl {
namespace {

int ClampToInt(int64_t v) {
  return static_cast<int>(std::min<int64_t>(v, std::numeric_limits<int>::max()));
}

}  // namespace

RpcOptions RpcOptionsFor(const v1::LimitsConfig& l, ClientSecurity security) {
  RpcOptions o;
  o.security = std::move(security);
  o.max_message_bytes = l.max_message_bytes();
  o.keepalive_time = absl::Milliseconds(l.keepalive_time_ms());
  o.keepalive_timeout = absl::Milliseconds(l.keepalive_timeout_ms());
  o.max_concurrent_streams = ClampToInt(int64_t{4} * l.max_streams_per_method());
  if (l.max_server_threads() > 0) o.max_server_threads = l.max_server_threads();
  return o;
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address, const RpcOptions& o) {
  if (absl::Status st = CheckTokenTransport(address, o.security); !st.ok()) {
    // A channel that fails every call with this error and never connects: the token stays
    // here, and every caller's retry loop and log say why.
    grpc_init();  // The lame channel is core's; the C++ channel keeps its own reference.
    std::shared_ptr<grpc::Channel> lame = grpc::CreateChannelInternal(
        "", grpc_lame_client_channel_create(address.c_str(), GRPC_STATUS_FAILED_PRECONDITION,
                                            std::string(st.message()).c_str()),
        {});
    grpc_shutdown();
    return lame;
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(ClampToInt(o.max_message_bytes));
  args.SetMaxSendMessageSize(ClampToInt(o.max_message_bytes));
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, ClampToInt(absl::ToInt64Milliseconds(o.keepalive_time)));
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
              ClampToInt(absl::ToInt64Milliseconds(o.keepalive_timeout)));
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);  // Keep pinging a quiet stream.
  std::shared_ptr<grpc::ChannelCredentials> credentials = ChannelCredentialsFor(o.security);
  if (!o.security.token) return grpc::CreateCustomChannel(address, credentials, args);
  return grpc::experimental::CreateCustomChannelWithInterceptors(address, credentials, args,
                                                                 TokenInterceptors(o.security));
}

void SleepWatchingChannel(grpc::Channel& channel, absl::Time until,
                          const std::function<bool()>& stop) {
  for (absl::Time now = absl::Now(); now < until && !(stop && stop()); now = absl::Now()) {
    // Watching a channel's state polls its connections: their handshakes and pings advance.
    const grpc_connectivity_state state = channel.GetState(/*try_to_connect=*/true);
    const absl::Time slice = std::min(until, now + absl::Milliseconds(100));
    if (state == GRPC_CHANNEL_SHUTDOWN) {  // Nothing to watch, and no change to wait for.
      absl::SleepFor(slice - now);
      continue;
    }
    channel.WaitForStateChange(state, absl::ToChronoTime(slice));
  }
}

void ConfigureServer(const RpcOptions& o, grpc::ServerBuilder* builder) {
  builder->SetMaxReceiveMessageSize(ClampToInt(o.max_message_bytes));
  builder->SetMaxSendMessageSize(ClampToInt(o.max_message_bytes));
  const int keepalive_ms = ClampToInt(absl::ToInt64Milliseconds(o.keepalive_time));
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, keepalive_ms);
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS,
                              ClampToInt(absl::ToInt64Milliseconds(o.keepalive_timeout)));
  builder->AddChannelArgument(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  // Accept the clients' pings at their rate (else the server answers GOAWAY "too_many_pings").
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MIN_RECV_PING_INTERVAL_WITHOUT_DATA_MS,
                              std::max(1, keepalive_ms / 2));
  // A peer that pings faster than that (a ping flood) gets GOAWAY after a few strikes.
  builder->AddChannelArgument(GRPC_ARG_HTTP2_MAX_PING_STRIKES, 2);
  builder->AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, o.max_concurrent_streams);
  grpc::ResourceQuota quota("rmarl-server");
  quota.SetMaxThreads(std::max(4, o.max_server_threads));
  builder->SetResourceQuota(quota);
}

}  // namespace rmarl
