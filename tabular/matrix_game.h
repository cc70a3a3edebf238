// Exact solution of a two-player zero-sum matrix game by linear programming.
#ifndef RMARL_TABULAR_MATRIX_GAME_H_
#define RMARL_TABULAR_MATRIX_GAME_H_

#include "Eigen/Core"

namespace rmarl::tabular {

struct MatrixGameSolution {
  double value = 0;     // max_x min_y x^T G y = min_y max_x x^T G y.
  Eigen::VectorXd row;  // The maximizer's optimal mixed strategy (rows of G).
  Eigen::VectorXd col;  // The minimizer's optimal mixed strategy (columns of G).
};

// Solves the game with payoff matrix `payoff` (rows maximize) by the simplex method on
//   max 1'w  s.t.  (G - min G + 1) w <= 1,  w >= 0,
// whose optimum is 1 / (value - min G + 1); w rescaled is the column player's strategy and
// the dual prices the row player's. The origin is feasible, so there is no phase one; Bland's
// rule prevents cycling and makes the result deterministic (a vertex of each optimal face).
MatrixGameSolution SolveMatrixGame(const Eigen::MatrixXd& payoff);

}  // namespace rmarl::tabular

#endif  // RMARL_TABULAR_MATRIX_GAME_H_
