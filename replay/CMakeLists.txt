# rmarl_replay: table, rate limiter, sampler, checkpoints and the gRPC service. No torch.
add_library(rmarl_replay rate_limiter.cc sampler.cc table.cc batch_prefetcher.cc checkpoint.cc service.cc server.cc client.cc)
target_link_libraries(rmarl_replay
  PUBLIC rmarl_core rmarl_grpc absl::synchronization absl::flat_hash_map absl::time
  PRIVATE ZLIB::ZLIB rmarl_warnings)

add_executable(rmarl-replay main.cc)
target_link_libraries(rmarl-replay PRIVATE rmarl_replay absl::flags absl::flags_parse rmarl_warnings)
