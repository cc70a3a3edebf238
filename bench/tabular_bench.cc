// tabular_bench: speed of the finite robust-game solvers.
//   (a) one robust stage-game solve on random games, by shape (actions, nature choices), as
//       the median over --reps runs of the mean over --games games, and how many needed the
//       approximate fallback;
//   (b) robust value iteration to 1e-10 on the shipped games (tabular/games), with the
//       Definition 2.1 check;
//   (c) robust Nash-Q samples per second on the shipped stochastic zero-sum game.
// Prints a table, then one JSON object on the last line.
//
// usage: tabular_bench [--games=N] [--reps=R] [--games_dir=DIR] [--json_out=FILE]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "bench/bench_util.h"
#include "tabular/game.h"
#include "tabular/nash_q.h"
#include "tabular/robust_vi.h"
#include "tabular/stage_game.h"

namespace rmarl::tabular {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

struct Shape {
  int m, n, c0, c1;
};

int Main(int argc, char** argv) {
  int64_t games = 100, reps = 3;
  std::string dir = std::string(RMARL_SOURCE_DIR) + "/tabular/games", json_out;
  if (!bench::ParseFlags(argc, argv, {{"--games", &games}, {"--reps", &reps}},
                         {{"--games_dir", &dir}, {"--json_out", &json_out}},
                         "tabular_bench [--games=N] [--reps=R] [--games_dir=DIR] [--json_out=F]")) {
    return 2;
  }
  std::vector<std::string> json;
  std::printf("%-22s %14s %14s %16s\n", "stage game", "ms per solve", "approximate",
              "most Newton solves");
  const Shape shapes[] = {{2, 2, 1, 1}, {3, 3, 1, 1}, {5, 5, 1, 1}, {8, 8, 1, 1}, {2, 2, 2, 2},
                          {3, 3, 2, 2}, {2, 2, 3, 3}, {3, 3, 3, 3}, {4, 4, 2, 1}};
  for (const Shape& sh : shapes) {
    std::vector<double> ms;
    int approximate = 0;
    int64_t most_solves = 0;
    for (int64_t r = 0; r < reps; ++r) {
      std::srand(static_cast<unsigned>(r + 1));
      std::vector<StageGame> batch(games);
      for (StageGame& g : batch) {
        for (int k = 0; k < sh.c0; ++k) g.payoffs[0].push_back(Eigen::MatrixXd::Random(sh.m, sh.n));
        for (int k = 0; k < sh.c1; ++k) g.payoffs[1].push_back(Eigen::MatrixXd::Random(sh.m, sh.n));
      }
      const Clock::time_point t0 = Clock::now();
      for (const StageGame& g : batch) {
        const StageSolution sol = SolveStageGame(g);
        approximate += sol.method == StageMethod::kApproximate;
        most_solves = std::max(most_solves, sol.newton_solves);
      }
      ms.push_back(1e3 * Seconds(t0) / static_cast<double>(games));
    }
    const std::string name = absl::StrFormat("%dx%d, nature %d/%d", sh.m, sh.n, sh.c0, sh.c1);
    std::printf("%-22s %14.3f %9d of %lld %16lld\n", name.c_str(), bench::Median(ms), approximate,
                static_cast<long long>(games * reps), static_cast<long long>(most_solves));
    json.push_back(absl::StrFormat(
        "{\"actions\":[%d,%d],\"nature_choices\":[%d,%d],\"ms_per_solve\":%.4f,"
        "\"approximate\":%d,\"games\":%d,\"most_newton_solves\":%d}",
        sh.m, sh.n, sh.c0, sh.c1, bench::Median(ms), approximate, games * reps, most_solves));
  }
  std::vector<std::string> vi_json;
  std::printf("\n%-26s %10s %10s %12s %12s\n", "value iteration", "iterations", "ms", "check ms",
              "epsilon");
  for (const char* name : {"two_state_zero_sum", "stochastic_zero_sum", "robust_matching_pennies",
                           "degraded_pennies", "risky_choice", "hedge"}) {
    absl::StatusOr<RobustGame> game = LoadRobustGame(absl::StrCat(dir, "/", name, ".textproto"));
    if (!game.ok()) {
      std::fprintf(stderr, "%s\n", std::string(game.status().message()).c_str());
      return 1;
    }
    std::vector<double> vi_ms, check_ms;
    RobustSolution vi;
    EquilibriumCheck check;
    for (int64_t r = 0; r < reps; ++r) {
      Clock::time_point t0 = Clock::now();
      vi = RobustValueIteration(*game);
      vi_ms.push_back(1e3 * Seconds(t0));
      t0 = Clock::now();
      check = CheckRobustEquilibrium(*game, vi.Policy());
      check_ms.push_back(1e3 * Seconds(t0));
    }
    std::printf("%-26s %10d %10.3f %12.3f %12.2g\n", name, vi.iterations, bench::Median(vi_ms),
                bench::Median(check_ms), check.epsilon);
    vi_json.push_back(absl::StrFormat(
        "{\"game\":\"%s\",\"iterations\":%d,\"converged\":%s,\"ms\":%.4f,\"check_ms\":%.4f,"
        "\"epsilon\":%.3g}",
        name, vi.iterations, vi.converged ? "true" : "false", bench::Median(vi_ms),
        bench::Median(check_ms), check.epsilon));
  }
  absl::StatusOr<RobustGame> game = LoadRobustGame(dir + "/stochastic_zero_sum.textproto");
  const RobustSolution vi = RobustValueIteration(*game);
  std::vector<double> rate;
  double error = 0;
  for (int64_t r = 0; r < reps; ++r) {
    NashQOptions o;
    o.steps = 200000;
    o.seed = static_cast<uint64_t>(r + 1);
    const Clock::time_point t0 = Clock::now();
    absl::StatusOr<NashQResult> q = RobustNashQ(*game, o, &vi);
    rate.push_back(static_cast<double>(o.steps) / Seconds(t0));
    error = q->trace.back().value_error;
  }
  std::printf("\nrobust Nash-Q, stochastic_zero_sum: %.0f samples/s (|V - V*| %.3g after 2e5)\n",
              bench::Median(rate), error);
  const std::string out = absl::StrFormat(
      "{\"bench\":\"tabular\",\"stage\":[%s],\"value_iteration\":[%s],"
      "\"nash_q\":{\"game\":\"stochastic_zero_sum\",\"samples_per_s\":%.0f,\"value_error\":%.4g}}",
      absl::StrJoin(json, ","), absl::StrJoin(vi_json, ","), bench::Median(rate), error);
  std::printf("%s\n", out.c_str());
  if (!json_out.empty()) {
    FILE* f = std::fopen(json_out.c_str(), "w");
    if (f == nullptr) return 1;
    std::fprintf(f, "%s\n", out.c_str());
    std::fclose(f);
  }
  return 0;
}

}  // namespace
}  // namespace rmarl::tabular

int main(int argc, char** argv) { return rmarl::tabular::Main(argc, argv); }
