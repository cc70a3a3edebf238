# rmarl_config: the experiment config loader and the values derived from a config (engine
# options, schema, nature half-width, rate limiter, the policy export's header). Depends on base,
# proto, envs and codec.
add_library(rmarl_config config.cc policy_header.cc)
target_link_libraries(rmarl_config PUBLIC rmarl_base rmarl_proto rmarl_envs rmarl_codec
                      PRIVATE rmarl_warnings)
