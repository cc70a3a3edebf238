// The example games shipped in tabular/games/, and inline game text, for the tabular tests.
#ifndef RMARL_TESTS_TABULAR_TEST_GAMES_H_
#define RMARL_TESTS_TABULAR_TEST_GAMES_H_

#include <cstdio>
#include <cstdlib>
#include <string>

#include "tabular/game.h"

namespace rmarl::tabular::testing {

// A game every test of this binary needs: a missing or broken one stops the binary with the
// loader's message rather than letting a test read an empty game.
inline RobustGame Must(absl::StatusOr<RobustGame> game) {
  if (!game.ok()) {
    std::fprintf(stderr, "test game: %s\n", std::string(game.status().message()).c_str());
    std::abort();
  }
  return *std::move(game);
}

inline std::string ShippedGamePath(const std::string& name) {
  return std::string(RMARL_SOURCE_DIR) + "/tabular/games/" + name + ".textproto";
}

// tabular/games/NAME.textproto.
inline RobustGame Load(const std::string& name) {
  return Must(LoadRobustGame(ShippedGamePath(name)));
}

inline RobustGame Parse(const std::string& text) { return Must(ParseRobustGame(text, "inline")); }

}  // namespace rmarl::tabular::testing

#endif  // RMARL_TESTS_TABULAR_TEST_GAMES_H_
