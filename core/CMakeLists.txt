# rmarl_core: config loading, columnar codec, status helpers, logging (no torch).
add_library(rmarl_core logging.cc text_proto.cc config.cc columnar.cc grpc_status.cc malloc_tuning.cc)
target_link_libraries(rmarl_core
  PUBLIC rmarl_proto rmarl_envs absl::status absl::statusor absl::strings absl::random_random
         spdlog::spdlog
         gRPC::grpc++
  PRIVATE rmarl_warnings)
target_compile_definitions(rmarl_core PUBLIC SPDLOG_ACTIVE_LEVEL=SPDLOG_LEVEL_DEBUG)

if(RMARL_WITH_TORCH)
  add_subdirectory(models)
endif()
