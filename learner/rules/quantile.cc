// The quantile critic's loss (learner/quantile_huber.h): QR-DQN's quantile Huber loss at
// kappa 1 and its gradient, one pass over the rows.
#include <algorithm>
#include <cmath>
#include <vector>

#include "learner/quantile_huber.h"

namespace rmarl::learner {

double QuantileMidpoint(int64_t k, int64_t n) {
  return (2.0 * static_cast<double>(k) + 1.0) / (2.0 * static_cast<double>(n));
}

double QuantileHuberLoss(const float* theta, const float* y, int64_t rows, int64_t n, float* grad) {
  std::vector<double> tau(n);
  for (int64_t i = 0; i < n; ++i) tau[i] = QuantileMidpoint(i, n);
  const double scale = 1.0 / (static_cast<double>(rows) * static_cast<double>(n));
  double loss = 0;
  for (int64_t r = 0; r < rows; ++r) {
    const float* q = theta + r * n;
    const float* t = y + r * n;
    for (int64_t i = 0; i < n; ++i) {
      double row_loss = 0, slope = 0;
      for (int64_t j = 0; j < n; ++j) {
        const double u = static_cast<double>(t[j]) - static_cast<double>(q[i]);
        const double weight = std::abs(tau[i] - (u < 0 ? 1.0 : 0.0));
        const double a = std::abs(u);
        row_loss += weight * (a <= 1.0 ? 0.5 * u * u : a - 0.5);
        slope += weight * std::clamp(u, -1.0, 1.0);
      }
      loss += row_loss;
      if (grad != nullptr) grad[r * n + i] = static_cast<float>(-slope * scale);
    }
  }
  return loss * scale;
}

}  // namespace rmarl::learner
