include(GoogleTest)

# One test binary per component keeps link times down on 2 cores.
add_executable(envs_test
  envs/rng_test.cc
  envs/world_test.cc
  envs/golden_test.cc
  envs/conformance_test.cc
  envs/reward_uncertainty_test.cc
  envs/vector_env_test.cc
  envs/bad_input_test.cc
  envs/metrics_test.cc)
target_link_libraries(envs_test PRIVATE rmarl_envs_golden nlohmann_json::nlohmann_json GTest::gmock GTest::gtest_main rmarl_warnings)
target_compile_options(envs_test PRIVATE -ffp-contract=off)
target_compile_definitions(envs_test PRIVATE
  RMARL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
gtest_discover_tests(envs_test DISCOVERY_TIMEOUT 60)

# The command-line parity checker on the shipped files, and on a tampered one (must fail).
file(GLOB RMARL_GOLDEN_FILES "${PROJECT_SOURCE_DIR}/tests/data/mpe_golden/*.json")
add_test(NAME envcheck.passes_on_reference_files COMMAND rmarl-envcheck ${RMARL_GOLDEN_FILES})
# Exit 1 with the FAIL verdict and the reason (not just any non-zero exit).
add_test(NAME envcheck.fails_on_tampered_file
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/expect_output.sh 1
          "observation +max_abs=1\\.000e-07 .*not_bit_identical=1 .*t=6"
          $<TARGET_FILE:rmarl-envcheck> "${PROJECT_SOURCE_DIR}/tests/data/envcheck/simple_tag_0_tampered.json")
add_test(NAME envcheck.fails_on_truncated_file
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/expect_output.sh 1
          "truncated\\.json: FAIL \\(error: .*malformed JSON"
          $<TARGET_FILE:rmarl-envcheck> "${PROJECT_SOURCE_DIR}/tests/data/envcheck/truncated.json")

add_executable(core_test core/config_test.cc)
target_link_libraries(core_test PRIVATE rmarl_core GTest::gmock GTest::gtest_main rmarl_warnings)
target_compile_definitions(core_test PRIVATE RMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(core_test DISCOVERY_TIMEOUT 60)

add_executable(replay_test
  replay/rate_limiter_test.cc
  replay/table_test.cc
  replay/sampler_test.cc
  replay/checkpoint_test.cc
  replay/service_test.cc
  replay/process_test.cc)
target_link_libraries(replay_test PRIVATE rmarl_replay GTest::gmock GTest::gtest_main rmarl_warnings)
target_compile_definitions(replay_test PRIVATE RMARL_REPLAY_BINARY="$<TARGET_FILE:rmarl-replay>")
add_dependencies(replay_test rmarl-replay)
gtest_discover_tests(replay_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Static checks of deploy/ (compose file, k8s manifests, Dockerfile, ConfigMap = configs).
# Needs the Debian packages docker-compose and python3-yaml; fails, not skips, without them.
add_test(NAME deploy.check
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deploy.sh
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(deploy.check PROPERTIES TIMEOUT 60)

if(RMARL_WITH_TORCH)
  add_executable(learner_test learner/multi_agent_ddpg_test.cc learner/nature_variants_test.cc
                learner/trainer_test.cc models/models_test.cc)
  target_link_libraries(learner_test PRIVATE rmarl_learner GTest::gmock GTest::gtest_main rmarl_warnings)
  gtest_discover_tests(learner_test DISCOVERY_TIMEOUT 60)

  # The distributed service as real processes (replay, learner, actors) on loopback. Serial:
  # each test runs four processes on this 2-core machine.
  add_executable(integration_test integration/cluster_test.cc)
  target_link_libraries(integration_test PRIVATE rmarl_replay GTest::gmock GTest::gtest_main
                        rmarl_warnings)
  target_compile_definitions(integration_test PRIVATE
    RMARL_REPLAY_BINARY="$<TARGET_FILE:rmarl-replay>"
    RMARL_LEARNER_BINARY="$<TARGET_FILE:rmarl-learner>"
    RMARL_ACTOR_BINARY="$<TARGET_FILE:rmarl-actor>"
    RMARLCTL_BINARY="$<TARGET_FILE:rmarlctl>")
  add_dependencies(integration_test rmarl-replay rmarl-learner rmarl-actor rmarlctl)
  gtest_discover_tests(integration_test DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

  # rmarlctl robust-game solve | learn, as a user runs it.
  add_test(NAME rmarlctl.robust_game
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tabular/robust_game_cli_test.sh
            $<TARGET_FILE:rmarlctl> ${PROJECT_SOURCE_DIR})
  set_tests_properties(rmarlctl.robust_game PROPERTIES TIMEOUT 120)

  # The README's main command, end to end on a tiny budget.
  add_test(NAME launch_local.tiny_run
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/launch_local_test.sh
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(launch_local.tiny_run PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                       ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")

  # The paper reproduction in --quick mode: train, cross-play, tables, plots, provenance.
  add_test(NAME reproduce_paper.quick
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/reproduce_quick_test.sh
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(reproduce_paper.quick PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
                       ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
  add_test(NAME nature_study.quick
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/nature_study_quick_test.sh
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(nature_study.quick PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
                       ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()

# Finite robust Markov games (tabular/): LP, stage games, robust VI, robust Nash-Q, files.
add_executable(tabular_test
  tabular/matrix_game_test.cc
  tabular/stage_game_test.cc
  tabular/game_test.cc
  tabular/robust_vi_test.cc
  tabular/nash_q_test.cc)
target_link_libraries(tabular_test PRIVATE rmarl_tabular GTest::gmock GTest::gtest_main rmarl_warnings)
target_compile_definitions(tabular_test PRIVATE RMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(tabular_test DISCOVERY_TIMEOUT 60)
