#include "envs/scenario.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace rmarl::envs {
namespace {

struct Registration {
  const char* name;
  const char* alias;  // The paper's name.
  std::unique_ptr<Scenario> (*make)();
};

// An explicit table rather than static self-registration: static libraries drop unreferenced
// registrar objects, and one list is easier to read than a linker trick.
constexpr Registration kRegistry[] = {
    {"simple_adversary", "physical_deception", &MakeSimpleAdversary},
    {"simple_push", "keep_away", &MakeSimplePush},
    {"simple_spread", "cooperative_navigation", &MakeSimpleSpread},
    {"simple_tag", "predator_prey", &MakeSimpleTag},
};

}  // namespace

int ScenarioInfo::num_adversaries() const {
  return static_cast<int>(
      std::count_if(agents.begin(), agents.end(), [](const AgentInfo& a) { return a.adversary; }));
}

int ScenarioInfo::max_obs_dim() const {
  int best = 0;
  for (const AgentInfo& a : agents) best = std::max(best, a.obs_dim);
  return best;
}

absl::StatusOr<std::unique_ptr<Scenario>> CreateScenario(std::string_view name) {
  for (const Registration& r : kRegistry) {
    if (name == r.name || name == r.alias) return r.make();
  }
  std::vector<std::string> valid;
  for (const Registration& r : kRegistry) valid.push_back(absl::StrCat(r.name, " (", r.alias, ")"));
  return absl::InvalidArgumentError(absl::StrCat("scenario: unknown name '", std::string(name),
                                                 "'; valid names: ", absl::StrJoin(valid, ", ")));
}

std::vector<std::string> RegisteredScenarios() {
  std::vector<std::string> names;
  for (const Registration& r : kRegistry) names.emplace_back(r.name);
  return names;
}

}  // namespace rmarl::envs
