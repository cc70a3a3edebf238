# rmarl_learner: the algorithms (LibTorch). The learner service and rmarl-train come with later
# issues.
add_library(rmarl_learner multi_agent_ddpg.cc)
target_link_libraries(rmarl_learner PUBLIC rmarl_models PRIVATE rmarl_warnings)
