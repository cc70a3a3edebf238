#include "tools/robust_game_report.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "nlohmann/json.hpp"

namespace rmarl::tools {
namespace {

using tabular::RewardSet;

std::vector<double> ToVector(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

std::string Distribution(const Eigen::VectorXd& p) {
  std::vector<std::string> parts;
  for (int k = 0; k < p.size(); ++k) parts.push_back(absl::StrFormat("%d:%.4f", k, p[k]));
  return absl::StrJoin(parts, " ");
}

// The nature's mix, named by the file's vertex indices ("v1") or "lower" for a box.
std::string NatureMix(const RewardSet& set, const Eigen::VectorXd& mix) {
  if (set.kind == RewardSet::Kind::kBox) return "box lower bound";
  if (set.vectors.size() == 1) return "known reward";
  std::vector<std::string> parts;
  for (int k = 0; k < mix.size(); ++k) {
    if (mix[k] > 1e-12) parts.push_back(absl::StrFormat("v%d:%.4f", set.choice_ids[k], mix[k]));
  }
  return absl::StrJoin(parts, " ");
}

nlohmann::json StatesJson(const tabular::RobustGame& game, const Eigen::MatrixXd& values,
                          const std::vector<tabular::StageSolution>& stage) {
  nlohmann::json states = nlohmann::json::array();
  for (int s = 0; s < game.num_states; ++s) {
    const tabular::StageSolution& sol = stage[s];
    nlohmann::json agents = nlohmann::json::array();
    for (int i = 0; i < game.num_agents(); ++i) {
      const RewardSet& set = game.reward[s][i];
      nlohmann::json nature = nlohmann::json::object();
      nature["kind"] = set.kind == RewardSet::Kind::kBox ? "box" : "vertices";
      nature["choices"] = set.choice_ids;
      nature["mix"] = ToVector(sol.nature[i]);
      agents.push_back({{"value", values(i, s)},
                        {"policy", ToVector(i == 0 ? sol.x : sol.y)},
                        {"nature", nature}});
    }
    states.push_back({{"name", game.state_names[s]},
                      {"method", tabular::StageMethodName(sol.method)},
                      {"stage_gain", sol.gain},
                      {"agents", agents}});
  }
  return states;
}

nlohmann::json CheckJson(const tabular::EquilibriumCheck& check, const Eigen::MatrixXd& values) {
  return {{"deviation_gain", check.gain},
          {"epsilon", check.epsilon},
          {"value_mismatch", (check.policy_value - values).cwiseAbs().maxCoeff()}};
}

}  // namespace

std::string GameSummary(const tabular::RobustGame& game) {
  std::vector<int> actions = game.num_actions;
  return absl::StrFormat("game %s: %d agent%s (%s actions), %d state%s, gamma %g\n",
                         game.name.empty() ? "(unnamed)" : game.name, game.num_agents(),
                         game.num_agents() == 1 ? "" : "s", absl::StrJoin(actions, " x "),
                         game.num_states, game.num_states == 1 ? "" : "s", game.gamma);
}

std::string SolutionTable(const tabular::RobustGame& game, const Eigen::MatrixXd& values,
                          const std::vector<tabular::StageSolution>& stage,
                          const tabular::EquilibriumCheck& check) {
  std::string out;
  absl::StrAppendFormat(&out, "%-12s %-5s %12s  %-28s %-26s %s\n", "state", "agent", "value",
                        "policy (action:prob)", "nature", "stage solve");
  for (int s = 0; s < game.num_states; ++s) {
    const tabular::StageSolution& sol = stage[s];
    for (int i = 0; i < game.num_agents(); ++i) {
      absl::StrAppendFormat(&out, "%-12s %-5d %12.6f  %-28s %-26s %s\n",
                            i == 0 ? game.state_names[s] : "", i, values(i, s),
                            Distribution(i == 0 ? sol.x : sol.y),
                            NatureMix(game.reward[s][i], sol.nature[i]),
                            i == 0 ? tabular::StageMethodName(sol.method) : "");
    }
  }
  std::vector<std::string> gains;
  for (double g : check.gain) gains.push_back(absl::StrFormat("%.3g", g));
  absl::StrAppendFormat(&out,
                        "residual (Definition 2.1): best stationary deviation gains %s per agent "
                        "(epsilon %.3g) against worst-case nature\n",
                        absl::StrJoin(gains, ", "), check.epsilon);
  absl::StrAppendFormat(&out, "values vs the policy's robust values: max |difference| %.3g\n",
                        (check.policy_value - values).cwiseAbs().maxCoeff());
  return out;
}

std::string SolveJson(const tabular::RobustGame& game, const tabular::RobustSolution& vi,
                      const tabular::EquilibriumCheck& check) {
  nlohmann::json j = {{"game", game.name},
                      {"agents", game.num_agents()},
                      {"gamma", game.gamma},
                      {"iterations", vi.iterations},
                      {"converged", vi.converged},
                      {"last_change", vi.last_change},
                      {"approximate_states", vi.approximate_states},
                      {"states", StatesJson(game, vi.value, vi.stage)},
                      {"residual", CheckJson(check, vi.value)}};
  return j.dump();
}

std::string LearnJson(const tabular::RobustGame& game, const tabular::NashQResult& learned,
                      const tabular::EquilibriumCheck& check, const tabular::RobustSolution& vi) {
  nlohmann::json trace = nlohmann::json::array();
  for (const tabular::NashQReport& r : learned.trace) {
    trace.push_back({{"step", r.step},
                     {"value_error", r.value_error},
                     {"q_error", r.q_error},
                     {"states_visited", r.states_visited}});
  }
  nlohmann::json j = {{"game", game.name},
                      {"agents", game.num_agents()},
                      {"gamma", game.gamma},
                      {"trace", trace},
                      {"visits", learned.visits},
                      {"states", StatesJson(game, learned.value, learned.stage)},
                      {"residual", CheckJson(check, learned.value)},
                      {"reference", {{"converged", vi.converged}, {"iterations", vi.iterations}}}};
  return j.dump();
}

std::string TraceHeader() {
  return absl::StrFormat("%12s %14s %14s %8s\n", "step", "|V - V*|", "|Q - Q*|", "visited");
}

std::string TraceLine(const tabular::NashQReport& r) {
  return absl::StrFormat("%12d %14.3e %14.3e %8d\n", r.step, r.value_error, r.q_error,
                         r.states_visited);
}

}  // namespace rmarl::tools
