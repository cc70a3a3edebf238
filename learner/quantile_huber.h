// The quantile Huber loss of QR-DQN (Dabney et al. 2018, "Distributional Reinforcement
// Learning with Quantile Regression", eq. 10 and Algorithm 1, kappa = 1) over raw float
// buffers, with its gradient: the loss of MultiAgentDdpg's quantile critic
// (algorithm.critic_quantiles). No LibTorch.
#ifndef RMARL_LEARNER_QUANTILE_HUBER_H_
#define RMARL_LEARNER_QUANTILE_HUBER_H_

#include <cstdint>

namespace rmarl::learner {

// tau_k = (2k + 1) / (2n) for k = 0 .. n - 1 (the paper's (2k - 1) / (2N), k = 1 .. N): the
// midpoints of the n equal quantile intervals.
double QuantileMidpoint(int64_t k, int64_t n);

// theta and y are [rows x n] row-major: theta[r][i] the critic's i-th quantile at row r, y[r][j]
// the j-th target sample of row r. Returns
//   (1 / rows) sum_r sum_i (1 / n) sum_j |tau_i - 1{u < 0}| L(u),  u = y[r][j] - theta[r][i],
// with L(u) = u^2 / 2 for |u| <= 1, |u| - 1/2 beyond (Huber at kappa 1): summed over the
// critic's quantiles i, averaged over the target samples j and the rows, as QR-DQN. With grad
// (not null), writes d loss / d theta ([rows x n]):
//   -(1 / (rows n)) sum_j |tau_i - 1{u < 0}| clamp(u, -1, 1).
// Sums in double; the gradient is rounded to float once.
double QuantileHuberLoss(const float* theta, const float* y, int64_t rows, int64_t n, float* grad);

}  // namespace rmarl::learner

#endif  // RMARL_LEARNER_QUANTILE_HUBER_H_
