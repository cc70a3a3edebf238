add_executable(env_bench env_bench.cc)
target_link_libraries(env_bench PRIVATE rmarl_envs rmarl_malloc rmarl_warnings)

add_library(rmarl_bench_echo echo.proto)
protobuf_generate(TARGET rmarl_bench_echo LANGUAGE cpp
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}" PROTOC_OUT_DIR "${CMAKE_CURRENT_BINARY_DIR}")
protobuf_generate(TARGET rmarl_bench_echo LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}" PROTOC_OUT_DIR "${CMAKE_CURRENT_BINARY_DIR}")
target_include_directories(rmarl_bench_echo PUBLIC "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(rmarl_bench_echo PUBLIC protobuf::libprotobuf gRPC::grpc++)

add_executable(replay_bench replay_bench.cc)
target_link_libraries(replay_bench PRIVATE rmarl_replay_rpc rmarl_malloc rmarl_bench_echo rmarl_warnings)

if(RMARL_WITH_TORCH)
  add_executable(learner_bench learner_bench.cc)
  target_link_libraries(learner_bench PRIVATE rmarl_learner rmarl_malloc rmarl_warnings)
endif()

add_executable(tabular_bench tabular_bench.cc)
target_link_libraries(tabular_bench PRIVATE rmarl_tabular rmarl_warnings)
target_compile_definitions(tabular_bench PRIVATE RMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
