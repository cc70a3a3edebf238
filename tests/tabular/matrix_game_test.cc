#include "tabular/matrix_game.h"

#include "gtest/gtest.h"

namespace rmarl::tabular {
namespace {

TEST(MatrixGameTest, RockPaperScissorsIsUniformWithValueZero) {
  Eigen::MatrixXd g(3, 3);
  g << 0, -1, 1, 1, 0, -1, -1, 1, 0;
  const MatrixGameSolution s = SolveMatrixGame(g);
  EXPECT_NEAR(s.value, 0, 1e-12);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(s.row[k], 1.0 / 3, 1e-12);
    EXPECT_NEAR(s.col[k], 1.0 / 3, 1e-12);
  }
}

TEST(MatrixGameTest, TwoByTwoMixedGameMatchesTheClosedForm) {
  // [[a, b], [c, d]] without a saddle point: p(row 0) = (d - c) / (a + d - b - c),
  // q(col 0) = (d - b) / (a + d - b - c), value (ad - bc) / (a + d - b - c).
  const double a = 4, b = -2, c = -1, d = 3;
  Eigen::MatrixXd g(2, 2);
  g << a, b, c, d;
  const double den = a + d - b - c;
  const MatrixGameSolution s = SolveMatrixGame(g);
  EXPECT_NEAR(s.value, (a * d - b * c) / den, 1e-12);
  EXPECT_NEAR(s.row[0], (d - c) / den, 1e-12);
  EXPECT_NEAR(s.col[0], (d - b) / den, 1e-12);
}

TEST(MatrixGameTest, SaddlePointIsPure) {
  Eigen::MatrixXd g(2, 3);
  g << 3, 1, 4, 2, 0, 5;  // Row 0 guarantees 1 (column 1); column 1 holds row 1 to 0 < 1.
  const MatrixGameSolution s = SolveMatrixGame(g);
  EXPECT_NEAR(s.value, 1, 1e-12);
  EXPECT_NEAR(s.row[0], 1, 1e-12);
  EXPECT_NEAR(s.col[1], 1, 1e-12);
}

TEST(MatrixGameTest, StrategiesAreOptimalOnRandomGames) {
  // Optimality certificate: the row strategy guarantees the value against every column and
  // the column strategy holds every row to it.
  std::srand(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % 5, n = 1 + (trial / 5) % 6;
    const Eigen::MatrixXd g = Eigen::MatrixXd::Random(m, n) * 10;
    const MatrixGameSolution s = SolveMatrixGame(g);
    ASSERT_NEAR(s.row.sum(), 1, 1e-12);
    ASSERT_NEAR(s.col.sum(), 1, 1e-12);
    ASSERT_GE(s.row.minCoeff(), 0);
    ASSERT_GE(s.col.minCoeff(), 0);
    EXPECT_GE((s.row.transpose() * g).minCoeff(), s.value - 1e-9) << g;
    EXPECT_LE((g * s.col).maxCoeff(), s.value + 1e-9) << g;
  }
}

TEST(MatrixGameTest, PayoffScaleDoesNotMatter) {
  // Nature picks [-3s, 8s] or [7s, -6s] against the agent's two actions: value 19s/12 with
  // x = (7/12, 5/12) at every scale s (a payoff-relative tolerance once broke this at 3e5).
  for (double s : {1e-6, 1.0, 3e5, 1e6, 1e9}) {
    Eigen::MatrixXd g(2, 2);
    g << -3 * s, 7 * s, 8 * s, -6 * s;
    const MatrixGameSolution r = SolveMatrixGame(g);
    EXPECT_NEAR(r.value, 19 * s / 12, 1e-12 * s) << "scale " << s;
    EXPECT_NEAR(r.row[0], 7.0 / 12, 1e-12) << "scale " << s;
  }
  // And the random certificate at large and tiny scales, with a constant offset on top.
  std::srand(5);
  for (int trial = 0; trial < 300; ++trial) {
    const double s = trial % 3 == 0 ? 1e6 : trial % 3 == 1 ? 1e-6 : 1e4;
    const int m = 1 + trial % 4, n = 1 + (trial / 4) % 5;
    const Eigen::MatrixXd g =
        (Eigen::MatrixXd::Random(m, n).array() * s + (trial % 2 ? 0 : 50 * s)).matrix();
    const MatrixGameSolution r = SolveMatrixGame(g);
    const double tol = 1e-9 * 50 * s;
    ASSERT_GE(r.row.minCoeff(), 0);
    ASSERT_GE(r.col.minCoeff(), 0);
    EXPECT_GE((r.row.transpose() * g).minCoeff(), r.value - tol) << "trial " << trial;
    EXPECT_LE((g * r.col).maxCoeff(), r.value + tol) << "trial " << trial;
  }
}

}  // namespace
}  // namespace rmarl::tabular
