# rmarl_learner: the algorithms, the single-process trainer, and the distributed learner's
# server (LearnerService, weight publication, status) (LibTorch).
add_library(rmarl_learner batch.cc multi_agent_ddpg.cc trainer.cc service.cc learner_server.cc)
target_link_libraries(rmarl_learner PUBLIC rmarl_models rmarl_replay_rpc rmarl_config PRIVATE rmarl_warnings)

add_executable(rmarl-train train_main.cc)
target_link_libraries(rmarl-train PRIVATE rmarl_learner absl::flags absl::flags_parse rmarl_warnings)

add_executable(rmarl-learner learner_main.cc)
target_link_libraries(rmarl-learner PRIVATE rmarl_learner absl::flags absl::flags_parse
                      rmarl_warnings)
