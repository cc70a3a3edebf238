add_executable(env_bench env_bench.cc)
target_link_libraries(env_bench PRIVATE rmarl_envs rmarl_warnings)
