# rmarl_envs: the particle games. Depends on base (status, Rng), Eigen and Abseil only: no
# torch, no gRPC, no protobuf messages. Built without FMA contraction or fast-math: the physics
# must match OpenAI's Python MPE bit for bit, which fixes the floating-point evaluation order.
add_library(rmarl_envs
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
  PUBLIC rmarl_base Eigen3::Eigen absl::status absl::statusor absl::span absl::strings
  PRIVATE rmarl_warnings)
target_compile_options(rmarl_envs PRIVATE -ffp-contract=off -fno-fast-math)

# Reader of reference trajectory files (JSON) and the parity check, shared by the tests and
# rmarl-envcheck. Kept out of rmarl_envs so the engine carries no JSON dependency.
add_library(rmarl_envs_golden golden.cc parity.cc)
target_link_libraries(rmarl_envs_golden
  PUBLIC rmarl_envs rmarl_base
  PRIVATE nlohmann_json::nlohmann_json rmarl_warnings)
target_compile_options(rmarl_envs_golden PRIVATE -ffp-contract=off)

add_executable(rmarl-envcheck envcheck_main.cc)
target_link_libraries(rmarl-envcheck PRIVATE rmarl_envs_golden rmarl_warnings)
