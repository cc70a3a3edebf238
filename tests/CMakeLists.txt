include(GoogleTest)

# rmarl_gtest(NAME SOURCES files... LIBS targets... [DEFS defs...] [TEST_PROPERTIES k v ...]):
# one GoogleTest binary, its tests registered with ctest. One binary per component keeps link
# times down on 2 cores.
function(rmarl_gtest name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;DEFS;TEST_PROPERTIES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main rmarl_warnings)
  if(T_DEFS)
    target_compile_definitions(${name} PRIVATE ${T_DEFS})
  endif()
  if(T_TEST_PROPERTIES)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${T_TEST_PROPERTIES})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# rmarl_script_test(NAME SCRIPT TIMEOUT [SERIAL] [ARGS args...]): a bash test of tests/scripts/,
# run from the source root with BUILD_DIR set to this build.
function(rmarl_script_test name script timeout)
  cmake_parse_arguments(T "SERIAL" "" "ARGS" ${ARGN})
  add_test(NAME ${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/${script} ${T_ARGS}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set(serial FALSE)
  if(T_SERIAL)
    set(serial TRUE)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} RUN_SERIAL ${serial}
                       ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endfunction()

rmarl_gtest(envs_test
  SOURCES envs/world_test.cc envs/golden_test.cc envs/conformance_test.cc
          envs/reward_uncertainty_test.cc envs/vector_env_test.cc envs/bad_input_test.cc
          envs/metrics_test.cc envs/continuous_actions_test.cc
  LIBS rmarl_envs_golden nlohmann_json::nlohmann_json
  DEFS RMARL_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
target_compile_options(envs_test PRIVATE -ffp-contract=off)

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

rmarl_gtest(base_config_test
  SOURCES base/rng_test.cc base/atomic_max_test.cc base/stable_hash_test.cc config/config_test.cc
          codec/weights_check_test.cc codec/policy_export_test.cc
  LIBS rmarl_config OpenSSL::Crypto
  DEFS RMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

rmarl_gtest(replay_test
  SOURCES replay/rate_limiter_test.cc replay/table_test.cc replay/sampler_test.cc
          replay/checkpoint_test.cc replay/service_test.cc replay/process_test.cc
          replay/limits_test.cc
  LIBS rmarl_replay_rpc
  DEFS RMARL_REPLAY_BINARY="$<TARGET_FILE:rmarl-replay>"
  TEST_PROPERTIES TIMEOUT 120)
add_dependencies(replay_test rmarl-replay)

# The retry classification and the writer's ack policy (no server, no LibTorch).
# Observability: CRC-32C against published check values, event-file framing and writer, the
# Prometheus exposition and histograms, the HTTP(S) server (loopback, test-made certificates).
rmarl_gtest(obs_test
  SOURCES obs/event_file_test.cc obs/prometheus_test.cc obs/http_server_test.cc rpc/test_certs.cc
  LIBS rmarl_obs PkgConfig::HTTPLIB OpenSSL::SSL OpenSSL::Crypto
  TEST_PROPERTIES TIMEOUT 60)

rmarl_gtest(rpc_test
  SOURCES rpc/retry_test.cc rpc/sleep_watching_test.cc actor/ack_policy_test.cc
  LIBS rmarl_actor_rpc)

# TLS and per-role authorization over loopback, with certificates the test makes (OpenSSL).
rmarl_gtest(security_test
  SOURCES rpc/security_test.cc rpc/test_certs.cc
  LIBS rmarl_replay_rpc rmarl_learner_service rmarl_config OpenSSL::Crypto
  TEST_PROPERTIES TIMEOUT 120)

# The holes of issue 32's review, each against real servers on loopback: open mode off
# loopback, tokens in the clear, certificate identity, the monitor role, per-caller stream
# caps and lifetimes, refusal-log limits, client text in logs; every method against every role.
rmarl_gtest(security_review_test
  SOURCES rpc/security_review_test.cc rpc/test_certs.cc
  LIBS rmarl_replay_rpc rmarl_learner_service rmarl_config rmarl_obs OpenSSL::Crypto
  TEST_PROPERTIES TIMEOUT 180)

# Item 3 of issue 32 end to end: OpenSSL's EVP_Digest made to fail by a preloaded shim.
add_library(evp_digest_fail_shim SHARED rpc/evp_digest_fail_shim.cc)
target_link_libraries(evp_digest_fail_shim PRIVATE ${CMAKE_DL_LIBS})
add_executable(digest_failure_test rpc/digest_failure_test.cc rpc/test_certs.cc)
target_link_libraries(digest_failure_test PRIVATE rmarl_rpc rmarl_config OpenSSL::Crypto
                      GTest::gtest_main rmarl_warnings)
add_test(NAME digest_failure_test COMMAND digest_failure_test)
set_tests_properties(digest_failure_test PROPERTIES TIMEOUT 60 ENVIRONMENT
                     "LD_PRELOAD=$<TARGET_FILE:evp_digest_fail_shim>")

# The actor's network side against in-process servers on loopback: the replay writer (acks,
# resend, accept_gap, refusal, backpressure) and the weight subscriber.
rmarl_gtest(actor_rpc_test
  SOURCES actor/writer_test.cc actor/weight_subscriber_test.cc
  LIBS rmarl_actor_rpc rmarl_learner_service rmarl_config
  TEST_PROPERTIES TIMEOUT 120)

# The layering of the layout table (README.md): no include runs against its arrows.
rmarl_script_test(layering.check layering_test.sh 60)
# No committed result holds a path of the machine that made it (scripts/strip_run_paths.py).
rmarl_script_test(results.no_machine_paths results_paths_test.sh 60)
# scripts/tables_report.py on planted evaluations: cells, verdicts, MADDPG's break, the budget.
rmarl_script_test(results.tables_report tables_report_test.sh 60)
# The studies' shared statistics (scripts/lib/study_stats.py) against hand computations.
add_test(NAME results.study_stats COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/study_stats_test.py)
# scripts/remedies_report.py on planted evaluations: closure, verdicts, the pilot's selection.
rmarl_script_test(results.remedies_report remedies_report_test.sh 60)
# Every committed study's report regenerates the same from its runs' records and evaluations.
rmarl_script_test(results.regenerate results_regenerate_test.sh 300)
if(RMARL_MALLOC STREQUAL "jemalloc" AND RMARL_WITH_TORCH)
  rmarl_script_test(allocator.executables_run_on_jemalloc allocator_test.sh 120)
endif()

# Static checks of deploy/ (compose file, k8s manifests, Dockerfile, ConfigMap = configs).
# Needs the Debian packages docker-compose and python3-yaml; fails, not skips, without them.
add_test(NAME deploy.check
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deploy.sh
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(deploy.check PROPERTIES TIMEOUT 60)

# scripts/netfault-test.sh's packet delayer: delay, jitter, loss and reordering of the packets
# an iptables NFQUEUE rule hands it (the kernels it runs on lack sch_netem). No dependencies.
add_executable(netem-lite netfault/netem_lite.cc)
target_link_libraries(netem-lite PRIVATE rmarl_warnings)

# The learner's serving and feeding side without LibTorch: boards and LearnerService (called
# directly), the round prefetcher (against an in-process replay server), the checkpointer and
# the progress meter.
rmarl_gtest(learner_service_test
  SOURCES learner/service_test.cc learner/round_prefetcher_test.cc learner/checkpointer_test.cc
          learner/progress_meter_test.cc learner/update_stats_test.cc
          learner/learner_metrics_test.cc learner/agent_pool_test.cc
  LIBS rmarl_learner_service rmarl_config rmarl_actor_rpc
  TEST_PROPERTIES TIMEOUT 120)

if(RMARL_WITH_TORCH)
  rmarl_gtest(learner_test
    SOURCES learner/multi_agent_ddpg_test.cc learner/nature_variants_test.cc
            learner/batch_test.cc learner/trainer_test.cc learner/learner_server_test.cc
            learner/parallel_agents_test.cc learner/policy_export_test.cc learner/remedies_test.cc
            learner/training_probe_test.cc models/models_test.cc
    LIBS rmarl_learner rmarl_eval
    # Learning tests train thousands of episodes: ~2 min on a quiet 2-core machine, near 5 on
    # a loaded one; the bound is for a hang, not a speed.
    TEST_PROPERTIES TIMEOUT 900)

  # The distributed service as real processes (replay, learner, actors) on loopback. Serial:
  # each test runs four processes on this 2-core machine.
  rmarl_gtest(integration_test
    SOURCES integration/cluster_test.cc
    LIBS rmarl_replay_rpc
    DEFS RMARL_REPLAY_BINARY="$<TARGET_FILE:rmarl-replay>"
         RMARL_LEARNER_BINARY="$<TARGET_FILE:rmarl-learner>"
         RMARL_ACTOR_BINARY="$<TARGET_FILE:rmarl-actor>"
         RMARLCTL_BINARY="$<TARGET_FILE:rmarlctl>"
    TEST_PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
  add_dependencies(integration_test rmarl-replay rmarl-learner rmarl-actor rmarlctl)

  # A game written in the test file alone (RMARL_REGISTER_SCENARIO), with different widths per
  # agent, trained through the actor loop, the replay server and the learner in one process;
  # then every registered game with each algorithm the same way, and evaluated.
  rmarl_gtest(scenario_plugin_test
    SOURCES integration/scenario_plugin_test.cc
    LIBS rmarl_actor rmarl_learner rmarl_replay_rpc rmarl_config rmarl_eval
    TEST_PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

  # rmarlctl robust-game solve | learn, as a user runs it.
  add_test(NAME rmarlctl.robust_game
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tabular/robust_game_cli_test.sh
            $<TARGET_FILE:rmarlctl> ${PROJECT_SOURCE_DIR})
  set_tests_properties(rmarlctl.robust_game PROPERTIES TIMEOUT 120)

  # The README's main command, end to end on a tiny budget.
  rmarl_script_test(launch_local.tiny_run launch_local_test.sh 300 SERIAL)
  # rmarl's own game end to end: launch-local with its config, rmarlctl eval, Python.
  rmarl_script_test(own_game.end_to_end own_game_test.sh 300 SERIAL)
  # README's game written in Python, trained by launch-local --python_env (rmarl.Actor).
  if(RMARL_PYTHON_BUILT)
    rmarl_script_test(launch_local.python_env python_env_test.sh 300 SERIAL)
  endif()
  # The same with the replay server hosted by the learner (--host_replay).
  rmarl_script_test(launch_local.host_replay launch_local_test.sh 300 SERIAL ARGS --host_replay)
  # The paper reproduction and the nature study in --quick mode: train, evaluate, report.
  rmarl_script_test(reproduce_paper.quick reproduce_quick_test.sh 900 SERIAL)
  rmarl_script_test(nature_study.quick nature_study_quick_test.sh 900 SERIAL)
  # scripts/sweep.py on a tiny spec: train, resume, retrain a stopped run, evaluate, refuse.
  rmarl_script_test(sweep.tiny sweep_test.sh 300 SERIAL)
  # Committed evaluations replayed from the runs' policy exports come out byte for byte.
  rmarl_script_test(results.policy_exports_replay results_policy_eval_test.sh 300)
  # TensorBoard event files of rmarl-train, read back by an independent reader.
  rmarl_script_test(tfevents.train tfevents_test.sh 180)
  # A real Prometheus scraping a tiny secured cluster; a headless chromium on the dashboard.
  rmarl_script_test(prometheus.scrape prometheus_test.sh 300 SERIAL)
  rmarl_script_test(dashboard.browser dashboard_test.sh 300 SERIAL)
  # --help of every binary and rmarlctl subcommand: usage and its own flags, exit 0.
  rmarl_script_test(cli.help cli_help_test.sh 120)
endif()

# Finite robust Markov games (tabular/): LP, stage games, robust VI, robust Nash-Q, files.
rmarl_gtest(tabular_test
  SOURCES tabular/matrix_game_test.cc tabular/stage_game_test.cc tabular/game_test.cc
          tabular/robust_vi_test.cc tabular/nash_q_test.cc
  LIBS rmarl_tabular
  DEFS RMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The Python module (python/): pytest with Debian's python3, against the golden episodes, its
# API contract, and rmarlctl eval. Registered when the module is built (pybind11 present).
if(RMARL_PYTHON_BUILT)
  add_test(NAME python.pytest
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/python/tests)
  set_tests_properties(python.pytest PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;RMARL_BUILD=${CMAKE_BINARY_DIR};RMARL_GOLDEN=${CMAKE_SOURCE_DIR}/tests/data/mpe_golden")
endif()
