# libFuzzer harnesses, one per parser or entry point that takes bytes from outside: run them
# with scripts/fuzz.sh. Each harness writes its own seed corpus, generated from real
# messages and files, when RMARL_FUZZ_WRITE_SEEDS names a directory (fuzz/fuzz_util.h).
function(rmarl_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${F_LIBS} rmarl_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE RMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  list(APPEND RMARL_FUZZERS ${name})
  set(RMARL_FUZZERS ${RMARL_FUZZERS} PARENT_SCOPE)
endfunction()

rmarl_fuzzer(insert_fuzz LIBS rmarl_replay_rpc rmarl_envs)
rmarl_fuzzer(prioritized_fuzz LIBS rmarl_replay rmarl_config)
rmarl_fuzzer(replay_checkpoint_fuzz LIBS rmarl_replay rmarl_config rmarl_envs)
rmarl_fuzzer(learner_state_fuzz LIBS rmarl_learner_service)
rmarl_fuzzer(config_fuzz LIBS rmarl_config)
rmarl_fuzzer(robust_game_fuzz LIBS rmarl_tabular)
rmarl_fuzzer(golden_fuzz LIBS rmarl_envs_golden nlohmann_json::nlohmann_json)
rmarl_fuzzer(weights_fuzz LIBS rmarl_codec rmarl_envs)
rmarl_fuzzer(policy_export_fuzz LIBS rmarl_codec OpenSSL::Crypto)
add_custom_target(fuzzers DEPENDS ${RMARL_FUZZERS})
