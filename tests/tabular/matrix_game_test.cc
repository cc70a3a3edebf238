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

}  // namespace
}  // namespace rmarl::tabular
