# rmarl_core: status helpers and logging shared by every component (no torch, no gRPC).
add_library(rmarl_core logging.cc)
target_link_libraries(rmarl_core
  PUBLIC absl::status absl::statusor absl::strings spdlog::spdlog
  PRIVATE rmarl_warnings)
target_compile_definitions(rmarl_core PUBLIC SPDLOG_ACTIVE_LEVEL=SPDLOG_LEVEL_DEBUG)
