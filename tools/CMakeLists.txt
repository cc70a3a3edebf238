# rmarlctl: the operator's CLI: `status` (gRPC only) and `eval` (cross-play of trained
# teams, LibTorch, in rmarl_eval).
add_library(rmarl_eval eval.cc)
target_link_libraries(rmarl_eval PUBLIC rmarl_models rmarl_core PRIVATE rmarl_warnings)

add_executable(rmarlctl rmarlctl.cc)
target_link_libraries(rmarlctl PRIVATE rmarl_eval rmarl_replay absl::flags absl::flags_parse
                      rmarl_warnings)
