# rmarl_actor: the rollout worker's loop, writer, weight subscriber and episode reporter.
# LibTorch only in policy.cc (the header hides it).
add_library(rmarl_actor actor.cc ack_policy.cc writer.cc weight_subscriber.cc episode_reporter.cc policy.cc)
target_link_libraries(rmarl_actor PUBLIC rmarl_models rmarl_replay_rpc rmarl_config absl::random_random
                      PRIVATE rmarl_warnings)

add_executable(rmarl-actor main.cc)
target_link_libraries(rmarl-actor PRIVATE rmarl_actor absl::flags absl::flags_parse
                      rmarl_warnings)
