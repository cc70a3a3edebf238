// Text and JSON renderings for `rmarlctl robust-game solve | learn`.
#ifndef RMARL_TOOLS_ROBUST_GAME_REPORT_H_
#define RMARL_TOOLS_ROBUST_GAME_REPORT_H_

#include <string>

#include "tabular/game.h"
#include "tabular/nash_q.h"
#include "tabular/robust_vi.h"

namespace rmarl::tools {

// One line describing the game: agents, actions, states, gamma.
std::string GameSummary(const tabular::RobustGame& game);

// Per state and agent: robust value, mixed policy, the nature's mix and the stage method;
// then the Definition 2.1 residual. `values` and `stage` come from VI or from Nash-Q.
std::string SolutionTable(const tabular::RobustGame& game, const Eigen::MatrixXd& values,
                          const std::vector<tabular::StageSolution>& stage,
                          const tabular::EquilibriumCheck& check);

std::string SolveJson(const tabular::RobustGame& game, const tabular::RobustSolution& vi,
                      const tabular::EquilibriumCheck& check);
std::string LearnJson(const tabular::RobustGame& game, const tabular::NashQResult& learned,
                      const tabular::EquilibriumCheck& check, const tabular::RobustSolution& vi);

std::string TraceHeader();
std::string TraceLine(const tabular::NashQReport& report);

}  // namespace rmarl::tools

#endif  // RMARL_TOOLS_ROBUST_GAME_REPORT_H_
