#include "tabular/matrix_game.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rmarl::tabular {

MatrixGameSolution SolveMatrixGame(const Eigen::MatrixXd& payoff) {
  const int m = static_cast<int>(payoff.rows());
  const int n = static_cast<int>(payoff.cols());
  // Work on G / max|G|, shifted into [1, 3]: every tableau entry is then O(1), so one absolute
  // tolerance fits games of any payoff scale (a tolerance relative to the payoffs made the
  // ratio test see false ties once payoffs reached ~1e5).
  const double scale = std::max(payoff.cwiseAbs().maxCoeff(), 1e-300);
  const Eigen::MatrixXd g = payoff / scale;
  const double shift = 1 - g.minCoeff();  // Makes every entry >= 1.
  // Tableau: m constraint rows over [w (n) | slack (m) | rhs], then the objective row holding
  // reduced costs (negative = improving) and, in its last entry, the objective value.
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(m + 1, n + m + 1);
  t.topLeftCorner(m, n) = g.array() + shift;
  t.block(0, n, m, m).setIdentity();
  t.topRightCorner(m, 1).setOnes();
  t.bottomLeftCorner(1, n).setConstant(-1);
  Eigen::VectorXi basis(m);
  for (int r = 0; r < m; ++r) basis[r] = n + r;

  constexpr double eps = 1e-12;
  // Bland's rule terminates within C(n + m, m) pivots; the bound is a guard, never reached.
  for (int pivots = 0; pivots < 100000; ++pivots) {
    int enter = -1;
    for (int j = 0; j < n + m; ++j) {
      if (t(m, j) < -eps) {
        enter = j;
        break;
      }
    }
    if (enter < 0) break;
    int leave = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < m; ++r) {
      if (t(r, enter) <= eps) continue;
      const double ratio = t(r, n + m) / t(r, enter);
      if (ratio < best - eps || (ratio <= best + eps && leave >= 0 && basis[r] < basis[leave])) {
        best = std::min(best, ratio);
        leave = r;
      }
    }
    // Bounded: every column of the shifted matrix is positive, so some row always limits.
    if (leave < 0) break;
    t.row(leave) /= t(leave, enter);
    for (int r = 0; r <= m; ++r) {
      if (r != leave && t(r, enter) != 0) t.row(r) -= t(r, enter) * t.row(leave);
    }
    basis[leave] = enter;
  }

  MatrixGameSolution out;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
  for (int r = 0; r < m; ++r) {
    if (basis[r] < n) w[basis[r]] = std::max(0.0, t(r, n + m));
  }
  Eigen::VectorXd u = t.block(m, n, 1, m).transpose().cwiseMax(0.0);
  const double total = w.sum();  // = 1 / (value + shift) = u.sum() at the optimum.
  out.col = w / total;
  out.row = u / u.sum();
  // = (1 / total - shift) * scale at the optimum; taken from the strategies, so it is exactly
  // what they guarantee each other.
  out.value = out.row.dot(payoff * out.col);
  return out;
}

}  // namespace rmarl::tabular
