#include "tabular/game.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "base/text_proto.h"
#include "rmarl/v1/robust_game.pb.h"

namespace rmarl::tabular {
namespace {

// Rows of P must sum to 1 within this (hand-written decimals such as 0.1 + 0.2 + 0.7).
constexpr double kProbabilityTolerance = 1e-9;
// A hand-written game bigger than this is a typo, and would make the solvers crawl.
constexpr int kMaxActions = 16;
constexpr int kMaxChoices = 8;
// P is stored densely (states x joint actions x states doubles): at most 2e8 bytes.
constexpr double kMaxTransitionEntries = 2.5e7;

absl::Status Error(const std::string& where, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(where, ": ", what));
}

absl::Status CheckFinite(const google::protobuf::RepeatedField<double>& values,
                         const std::string& where) {
  for (int k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k])) {
      return Error(absl::StrCat(where, "[", k, "]"),
                   absl::StrCat("must be finite, got ", values[k]));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Eigen::VectorXd> RewardVectorOf(const google::protobuf::RepeatedField<double>& r,
                                               int joint_actions, const std::string& where) {
  if (r.size() != joint_actions) {
    return Error(where, absl::StrCat("has ", r.size(), " entries, want ", joint_actions,
                                     " (one per joint action)"));
  }
  RMARL_RETURN_IF_ERROR(CheckFinite(r, where));
  Eigen::VectorXd v(joint_actions);
  for (int a = 0; a < joint_actions; ++a) v[a] = r[a];
  return v;
}

// The nature's choices: a box's lower bound, or the listed vectors less those that are
// entrywise >= another one (the first of exact duplicates is kept).
void SetChoices(RewardSet* set) {
  set->choices.clear();
  set->choice_ids.clear();
  if (set->kind == RewardSet::Kind::kBox) {
    set->choices.push_back(set->lower);
    set->choice_ids.push_back(-1);
    return;
  }
  const int n = static_cast<int>(set->vectors.size());
  for (int k = 0; k < n; ++k) {
    bool dominated = false;
    for (int j = 0; j < n && !dominated; ++j) {
      if (j == k) continue;
      const bool geq = (set->vectors[k].array() >= set->vectors[j].array()).all();
      const bool equal = set->vectors[k] == set->vectors[j];
      dominated = geq && (!equal || j < k);
    }
    if (!dominated) {
      set->choices.push_back(set->vectors[k]);
      set->choice_ids.push_back(k);
    }
  }
}

absl::StatusOr<RewardSet> RewardSetFromSpec(const v1::RewardUncertaintySet& spec, int joint_actions,
                                            const std::string& where) {
  RewardSet set;
  switch (spec.set_case()) {
    case v1::RewardUncertaintySet::kBox: {
      set.kind = RewardSet::Kind::kBox;
      RMARL_ASSIGN_OR_RETURN(set.lower, RewardVectorOf(spec.box().lower(), joint_actions,
                                                       absl::StrCat(where, ".box.lower")));
      RMARL_ASSIGN_OR_RETURN(set.upper, RewardVectorOf(spec.box().upper(), joint_actions,
                                                       absl::StrCat(where, ".box.upper")));
      for (int a = 0; a < joint_actions; ++a) {
        if (set.lower[a] > set.upper[a]) {
          return Error(absl::StrCat(where, ".box"),
                       absl::StrCat("lower[", a, "] = ", set.lower[a], " > upper[", a,
                                    "] = ", set.upper[a]));
        }
      }
      break;
    }
    case v1::RewardUncertaintySet::kVertices: {
      set.kind = RewardSet::Kind::kVertices;
      const auto& vectors = spec.vertices().vector();
      if (vectors.empty()) {
        return Error(absl::StrCat(where, ".vertices"), "is empty; give at least one vector");
      }
      if (vectors.size() > kMaxChoices) {
        return Error(absl::StrCat(where, ".vertices"),
                     absl::StrCat("has ", vectors.size(), " vectors, at most ", kMaxChoices,
                                  " are supported"));
      }
      for (int k = 0; k < vectors.size(); ++k) {
        RMARL_ASSIGN_OR_RETURN(Eigen::VectorXd v,
                               RewardVectorOf(vectors[k].r(), joint_actions,
                                              absl::StrCat(where, ".vertices.vector[", k, "].r")));
        set.vectors.push_back(std::move(v));
      }
      break;
    }
    default:
      return Error(where,
                   "has no set; give `box { lower: ... upper: ... }` or "
                   "`vertices { vector { r: ... } }`");
  }
  SetChoices(&set);
  return set;
}

// Row a of P at a state: `next: STATE` or a probability per state (normalized to sum 1).
absl::Status TransitionRowFromSpec(const v1::TransitionRow& row, int num_states,
                                   const std::string& rw, Eigen::RowVectorXd* out) {
  Eigen::RowVectorXd& p = *out;
  p = Eigen::RowVectorXd::Zero(num_states);
  if (row.has_next() == !row.p().empty()) {
    return Error(rw, "give either `next: STATE` or `p: [...]` (one probability per state)");
  }
  if (row.has_next()) {
    if (row.next() < 0 || row.next() >= num_states) {
      return Error(absl::StrCat(rw, ".next"),
                   absl::StrCat("must be in [0, ", num_states, "), got ", row.next()));
    }
    p[row.next()] = 1;
    return absl::OkStatus();
  }
  if (row.p_size() != num_states) {
    return Error(absl::StrCat(rw, ".p"), absl::StrCat("has ", row.p_size(), " entries, want ",
                                                      num_states, " (one per state)"));
  }
  double sum = 0;
  for (int t = 0; t < num_states; ++t) {
    const double v = row.p(t);
    if (!(v >= 0 && v <= 1)) {
      return Error(absl::StrCat(rw, ".p[", t, "]"),
                   absl::StrCat("must be a probability in [0, 1], got ", v));
    }
    p[t] = v;
    sum += v;
  }
  if (std::abs(sum - 1) > kProbabilityTolerance) {
    return Error(absl::StrCat(rw, ".p"), absl::StrCat("sums to ", sum, ", want 1"));
  }
  p /= sum;  // Exactly stochastic.
  return absl::OkStatus();
}

// gamma, the action counts, the state count and the initial state.
absl::Status SetShape(const v1::RobustGameSpec& spec, RobustGame* game) {
  game->name = spec.name();
  if (!(spec.gamma() >= 0 && spec.gamma() < 1)) {
    return Error("gamma", absl::StrCat("must be in [0, 1), got ", spec.gamma()));
  }
  game->gamma = spec.gamma();
  if (spec.num_actions().empty()) {
    return Error("num_actions", "is empty; give one entry per agent");
  }
  if (spec.num_actions_size() > kMaxAgents) {
    return Error("num_actions", absl::StrCat("has ", spec.num_actions_size(),
                                             " agents; the solvers handle 1 or ", kMaxAgents));
  }
  game->num_joint_actions = 1;
  for (int i = 0; i < spec.num_actions_size(); ++i) {
    const int m = spec.num_actions(i);
    if (m < 1 || m > kMaxActions) {
      return Error(absl::StrCat("num_actions[", i, "]"),
                   absl::StrCat("must be in [1, ", kMaxActions, "], got ", m));
    }
    game->num_actions.push_back(m);
    game->num_joint_actions *= m;
  }
  const int num_states = spec.states_size();
  if (num_states == 0) return Error("states", "is empty; give at least one state");
  const double entries = static_cast<double>(num_states) * num_states * game->num_joint_actions;
  if (entries > kMaxTransitionEntries) {
    return Error("states", absl::StrCat("has ", num_states, " states: P would hold ", entries,
                                        " entries (states x joint actions x states), at most ",
                                        kMaxTransitionEntries, " are supported"));
  }
  game->num_states = num_states;
  if (spec.initial_state() < 0 || spec.initial_state() >= num_states) {
    return Error("initial_state",
                 absl::StrCat("must be in [0, ", num_states, "), got ", spec.initial_state()));
  }
  game->initial_state = spec.initial_state();
  return absl::OkStatus();
}

// State s: its name, its rows of P and every agent's reward set.
absl::Status AddState(const v1::RobustGameState& state, int s, RobustGame* game) {
  const int joint = game->num_joint_actions;
  const std::string where = state.name().empty()
                                ? absl::StrCat("states[", s, "]")
                                : absl::StrCat("states[", s, "] (\"", state.name(), "\")");
  game->state_names.push_back(state.name().empty() ? absl::StrCat("s", s) : state.name());
  if (state.transition_size() != joint) {
    return Error(absl::StrCat(where, ".transition"),
                 absl::StrCat("has ", state.transition_size(), " rows, want ", joint,
                              " (one per joint action)"));
  }
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(joint, game->num_states);
  Eigen::RowVectorXd row;
  for (int a = 0; a < joint; ++a) {
    RMARL_RETURN_IF_ERROR(TransitionRowFromSpec(state.transition(a), game->num_states,
                                                absl::StrCat(where, ".transition[", a, "]"), &row));
    p.row(a) = row;
  }
  game->transition.push_back(std::move(p));
  if (state.reward_size() != game->num_agents()) {
    return Error(absl::StrCat(where, ".reward"),
                 absl::StrCat("has ", state.reward_size(), " sets, want ", game->num_agents(),
                              " (one per agent)"));
  }
  std::vector<RewardSet> sets;
  for (int i = 0; i < game->num_agents(); ++i) {
    RMARL_ASSIGN_OR_RETURN(
        RewardSet set,
        RewardSetFromSpec(state.reward(i), joint, absl::StrCat(where, ".reward[", i, "]")));
    sets.push_back(std::move(set));
  }
  game->reward.push_back(std::move(sets));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<RobustGame> RobustGameFromSpec(const v1::RobustGameSpec& spec) {
  RobustGame game;
  RMARL_RETURN_IF_ERROR(SetShape(spec, &game));
  for (int s = 0; s < game.num_states; ++s) {
    RMARL_RETURN_IF_ERROR(AddState(spec.states(s), s, &game));
  }
  return game;
}

absl::StatusOr<RobustGame> ParseRobustGame(const std::string& text, const std::string& source) {
  v1::RobustGameSpec spec;
  RMARL_RETURN_IF_ERROR(MergeTextProto(text, source, &spec));
  absl::StatusOr<RobustGame> game = RobustGameFromSpec(spec);
  if (!game.ok()) {
    return absl::Status(game.status().code(), absl::StrCat(source, ": ", game.status().message()));
  }
  return game;
}

absl::StatusOr<RobustGame> LoadRobustGame(const std::string& path) {
  RMARL_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
  return ParseRobustGame(text, path);
}

}  // namespace rmarl::tabular
