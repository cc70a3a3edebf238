# rmarl_learner: the algorithms and the single-process trainer (LibTorch). The learner service
# comes with the distributed-service issue.
add_library(rmarl_learner batch.cc multi_agent_ddpg.cc trainer.cc)
target_link_libraries(rmarl_learner PUBLIC rmarl_models rmarl_replay PRIVATE rmarl_warnings)

add_executable(rmarl-train train_main.cc)
target_link_libraries(rmarl-train PRIVATE rmarl_learner absl::flags absl::flags_parse rmarl_warnings)
