# rmarl_replay: the table, samplers, rate limiter, checkpoints and batch prefetcher: no gRPC,
# no engine. rmarl_replay_rpc: the gRPC service, the server (which reads the config) and the
# client.
add_library(rmarl_replay rate_limiter.cc sampler.cc table.cc batch_prefetcher.cc checkpoint.cc)
target_link_libraries(rmarl_replay
  PUBLIC rmarl_base rmarl_codec rmarl_proto absl::synchronization absl::flat_hash_map absl::time
  PRIVATE ZLIB::ZLIB rmarl_warnings)

add_library(rmarl_replay_rpc service.cc server.cc client.cc metrics.cc)
target_link_libraries(rmarl_replay_rpc
  PUBLIC rmarl_replay rmarl_rpc rmarl_config rmarl_grpc rmarl_obs
  PRIVATE rmarl_warnings)

add_executable(rmarl-replay main.cc)
target_link_libraries(rmarl-replay PRIVATE rmarl_replay_rpc rmarl_malloc rmarl_security_flags absl::flags absl::flags_parse rmarl_warnings)
