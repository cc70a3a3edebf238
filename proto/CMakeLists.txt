# rmarl_proto: the wire contract (package rmarl.v1), generated C++ messages and gRPC stubs.
set(RMARL_PROTOS
  rmarl/v1/config.proto
  rmarl/v1/transition.proto
  rmarl/v1/replay.proto
  rmarl/v1/learner.proto
  rmarl/v1/checkpoint.proto
  rmarl/v1/robust_game.proto
  rmarl/v1/tfevent.proto
  rmarl/v1/policy.proto)
set(RMARL_SERVICE_PROTOS rmarl/v1/replay.proto rmarl/v1/learner.proto)

add_library(rmarl_proto ${RMARL_PROTOS})
set(RMARL_PROTO_OUT "${CMAKE_CURRENT_BINARY_DIR}/gen")
file(MAKE_DIRECTORY "${RMARL_PROTO_OUT}")
protobuf_generate(TARGET rmarl_proto LANGUAGE cpp
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}" PROTOC_OUT_DIR "${RMARL_PROTO_OUT}")

add_library(rmarl_grpc ${RMARL_SERVICE_PROTOS})
protobuf_generate(TARGET rmarl_grpc LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}" PROTOC_OUT_DIR "${RMARL_PROTO_OUT}")
# The .proto sources themselves are not compiled into rmarl_grpc; only its generated stubs.
set_source_files_properties(${RMARL_SERVICE_PROTOS} TARGET_DIRECTORY rmarl_grpc PROPERTIES HEADER_FILE_ONLY ON)

target_include_directories(rmarl_proto PUBLIC "${RMARL_PROTO_OUT}")
target_link_libraries(rmarl_proto PUBLIC protobuf::libprotobuf)
target_link_libraries(rmarl_grpc PUBLIC rmarl_proto gRPC::grpc++)
