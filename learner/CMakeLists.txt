# rmarl_learner_service: the learner's serving and feeding side, without LibTorch (so the clang
# thread-safety build checks it): weight and status boards, LearnerService, the round
# prefetcher, the checkpointer, the progress meter and the agent-parallel rounds' thread pool.
add_library(rmarl_learner_service weight_board.cc status_board.cc learner_service.cc
            round_prefetcher.cc checkpointer.cc progress_meter.cc learner_metrics.cc dashboard.cc
            update_stats.cc agent_pool.cc)
target_link_libraries(rmarl_learner_service
  PUBLIC rmarl_replay_rpc rmarl_rpc rmarl_base rmarl_grpc rmarl_obs
  PRIVATE ZLIB::ZLIB rmarl_warnings)

if(NOT RMARL_WITH_TORCH)
  return()
endif()

# rmarl_learner: the algorithms (LibTorch: MultiAgentDdpg, its core in multi_agent_ddpg.cc and
# each rule beyond MADDPG and each reward-noise remedy in rules/), the single-process trainer
# and the distributed learner's wiring (LearnerServer).
add_library(rmarl_learner batch.cc multi_agent_ddpg.cc ddpg_options.cc ddpg_checkpoint.cc policy_writer.cc
            training_probe.cc rules/m3ddpg.cc rules/rmaddpg.cc rules/td3.cc rules/quantile.cc
            trainer.cc learner_server.cc)
target_link_libraries(rmarl_learner
  PUBLIC rmarl_models rmarl_learner_service rmarl_replay_rpc rmarl_config
  PRIVATE rmarl_warnings)

add_executable(rmarl-train train_main.cc)
target_link_libraries(rmarl-train PRIVATE rmarl_learner rmarl_malloc absl::flags absl::flags_parse rmarl_warnings)

add_executable(rmarl-learner learner_main.cc)
target_link_libraries(rmarl-learner PRIVATE rmarl_learner rmarl_malloc rmarl_security_flags absl::flags absl::flags_parse
                      rmarl_warnings)
