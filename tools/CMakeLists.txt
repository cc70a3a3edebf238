# rmarlctl: the operator's CLI (status now; evaluation with issue 6). No LibTorch.
add_executable(rmarlctl rmarlctl.cc)
target_link_libraries(rmarlctl PRIVATE rmarl_replay absl::flags absl::flags_parse rmarl_warnings)
