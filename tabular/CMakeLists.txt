# rmarl_tabular: finite robust Markov games (paper §3.1): game files, stage-game equilibria
# (LP, support enumeration), robust value iteration, robust Nash-Q. Eigen and protobuf only.
add_library(rmarl_tabular game.cc matrix_game.cc stage_game.cc robust_vi.cc nash_q.cc)
target_link_libraries(rmarl_tabular PUBLIC rmarl_base rmarl_proto Eigen3::Eigen absl::status absl::statusor
                      PRIVATE rmarl_warnings)
