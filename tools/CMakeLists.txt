# rmarlctl: the operator's CLI: `status` (gRPC only), `eval` (cross-play of trained teams,
# LibTorch, in rmarl_eval) and `robust-game` (the tabular solvers, no LibTorch).
add_library(rmarl_eval eval.cc)
target_link_libraries(rmarl_eval PUBLIC rmarl_models rmarl_config PRIVATE rmarl_warnings)

add_library(rmarl_robust_game_report robust_game_report.cc)
target_link_libraries(rmarl_robust_game_report PUBLIC rmarl_tabular
                      PRIVATE nlohmann_json::nlohmann_json rmarl_warnings)

add_executable(rmarlctl rmarlctl.cc ctl_status.cc ctl_eval.cc ctl_policy.cc ctl_robust_game.cc)
target_link_libraries(rmarlctl PRIVATE rmarl_malloc rmarl_security_flags rmarl_eval rmarl_robust_game_report rmarl_replay_rpc
                      absl::flags absl::flags_parse rmarl_warnings)
