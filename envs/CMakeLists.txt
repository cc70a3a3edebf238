# rmarl_envs: the particle games. Depends on Eigen and Abseil's status/span only: no torch,
# no gRPC. Built without FMA contraction or fast-math: the physics must match the Python
# reference bit for bit (shared SPEC §8).
add_library(rmarl_envs
  rng.cc
  world.cc
  scenario.cc
  scenarios/simple_spread.cc
  scenarios/simple_push.cc
  scenarios/simple_adversary.cc
  scenarios/simple_tag.cc
  reward_uncertainty.cc
  env.cc
  vector_env.cc)
target_link_libraries(rmarl_envs
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::span absl::strings
  PRIVATE rmarl_warnings)
target_compile_options(rmarl_envs PRIVATE -ffp-contract=off -fno-fast-math)

# Reader of reference trajectory files (JSON) and the parity check, shared by the tests and
# rmarl-envcheck. Kept out of rmarl_envs so the engine carries no JSON dependency.
add_library(rmarl_envs_golden golden.cc parity.cc)
target_link_libraries(rmarl_envs_golden
  PUBLIC rmarl_envs rmarl_core
  PRIVATE nlohmann_json::nlohmann_json rmarl_warnings)
target_compile_options(rmarl_envs_golden PRIVATE -ffp-contract=off)

add_executable(rmarl-envcheck envcheck_main.cc)
target_link_libraries(rmarl-envcheck PRIVATE rmarl_envs_golden rmarl_warnings)
