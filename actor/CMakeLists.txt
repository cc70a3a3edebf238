# rmarl_actor_rpc: the actor's network side without LibTorch (so the clang thread-safety
# build checks it): the replay writer and its ack policy, the weight subscriber and the
# episode reporter, the /metrics text.
add_library(rmarl_actor_rpc ack_policy.cc writer.cc weight_subscriber.cc episode_reporter.cc
            actor_metrics.cc)
target_link_libraries(rmarl_actor_rpc PUBLIC rmarl_replay_rpc rmarl_rpc rmarl_base rmarl_grpc
                      rmarl_obs PRIVATE rmarl_warnings)

if(NOT RMARL_WITH_TORCH)
  return()
endif()

# rmarl_actor: the rollout worker's loop (ActorLoop) and its policy; LibTorch only in
# policy.cc (the header hides it).
add_library(rmarl_actor actor.cc policy.cc game_batch.cc)
target_link_libraries(rmarl_actor PUBLIC rmarl_actor_rpc rmarl_models rmarl_config
                      absl::random_random PRIVATE rmarl_warnings)

add_executable(rmarl-actor main.cc)
target_link_libraries(rmarl-actor PRIVATE rmarl_actor rmarl_malloc rmarl_security_flags absl::flags absl::flags_parse
                      rmarl_warnings)
