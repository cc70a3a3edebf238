#include "tabular/stage_game.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "Eigen/QR"
#include "tabular/matrix_game.h"

namespace rmarl::tabular {
namespace {

constexpr int kNewtonIterations = 15;
// Newton starts for a bilinear support system (some nature mixing).
constexpr int kBilinearStarts = 8;

std::vector<int> Members(uint32_t mask) {
  std::vector<int> out;
  for (int k = 0; mask != 0; ++k, mask >>= 1) {
    if (mask & 1) out.push_back(k);
  }
  return out;
}

Eigen::VectorXd Uniform(int size) { return Eigen::VectorXd::Constant(size, 1.0 / size); }

// The agents' strategies and the natures' mixes of one candidate.
struct Profile {
  Eigen::VectorXd x, y, q, r;
};

// Solves the equilibrium equations with the supports fixed:
//   agent 0 indifferent on S0 against sum_k q_k A_k y, nature 0 indifferent on K0 (x'A_k y),
//   agent 1 indifferent on S1 against sum_l r_l B_l' x, nature 1 indifferent on K1 (x'B_l y),
//   each distribution summing to 1,
// by Newton's method (minimum-norm steps, so degenerate games with a continuum of solutions
// still converge). Linear when both natures are pure, where it converges in two steps from
// the uniform point (start 0); bilinear otherwise, where a solution may lie elsewhere, so
// starts 1, 2, ... are fixed pseudo-random points. False when it does not converge.
bool SolveOnSupports(const StageGame& g, const Supports& sup, int start, Profile* out) {
  const std::vector<int> s0 = Members(sup.mask[0]), s1 = Members(sup.mask[1]),
                         k0 = Members(sup.mask[2]), k1 = Members(sup.mask[3]);
  const int p0 = static_cast<int>(s0.size()), p1 = static_cast<int>(s1.size()),
            p2 = static_cast<int>(k0.size()), p3 = static_cast<int>(k1.size());
  const int o_y = p0, o_q = p0 + p1, o_r = o_q + p2, o_v = o_r + p3;
  const int d = o_v + 4;
  const int m = g.rows(), n = g.cols();
  const auto& A = g.payoffs[0];
  const auto& B = g.payoffs[1];

  Eigen::VectorXd z = Eigen::VectorXd::Zero(d);
  {
    std::mt19937_64 rng(0x9e3779b97f4a7c15ull * static_cast<uint64_t>(start + 1));
    const int offsets[4] = {0, o_y, o_q, o_r};
    const int sizes[4] = {p0, p1, p2, p3};
    for (int b = 0; b < 4; ++b) {
      for (int j = 0; j < sizes[b]; ++j) {
        z[offsets[b] + j] = start == 0 ? 1.0 : 0.05 + static_cast<double>(rng() >> 11) * 0x1.0p-53;
      }
      z.segment(offsets[b], sizes[b]) /= z.segment(offsets[b], sizes[b]).sum();
    }
  }
  Eigen::VectorXd x(m), y(n), f(d);
  Eigen::MatrixXd jac(d, d);
  auto unpack = [&] {
    x.setZero();
    y.setZero();
    for (int j = 0; j < p0; ++j) x[s0[j]] = z[j];
    for (int j = 0; j < p1; ++j) y[s1[j]] = z[o_y + j];
  };
  auto evaluate = [&] {
    unpack();
    f.setZero();
    jac.setZero();
    Eigen::MatrixXd aq = Eigen::MatrixXd::Zero(m, n), br = Eigen::MatrixXd::Zero(m, n);
    for (int j = 0; j < p2; ++j) aq += z[o_q + j] * A[k0[j]];
    for (int j = 0; j < p3; ++j) br += z[o_r + j] * B[k1[j]];
    int row = 0;
    const Eigen::VectorXd aqy = aq * y;
    for (int i = 0; i < p0; ++i, ++row) {  // Agent 0 indifferent on S0.
      f[row] = aqy[s0[i]] - z[o_v];
      for (int j = 0; j < p1; ++j) jac(row, o_y + j) = aq(s0[i], s1[j]);
      for (int j = 0; j < p2; ++j) jac(row, o_q + j) = (A[k0[j]].row(s0[i]) * y)(0);
      jac(row, o_v) = -1;
    }
    for (int j = 0; j < p2; ++j, ++row) {  // Nature 0 indifferent on K0.
      const Eigen::VectorXd ay = A[k0[j]] * y;
      const Eigen::VectorXd xa = A[k0[j]].transpose() * x;
      f[row] = x.dot(ay) - z[o_v + 1];
      for (int i = 0; i < p0; ++i) jac(row, i) = ay[s0[i]];
      for (int i = 0; i < p1; ++i) jac(row, o_y + i) = xa[s1[i]];
      jac(row, o_v + 1) = -1;
    }
    const Eigen::VectorXd brx = br.transpose() * x;
    for (int i = 0; i < p1; ++i, ++row) {  // Agent 1 indifferent on S1.
      f[row] = brx[s1[i]] - z[o_v + 2];
      for (int j = 0; j < p0; ++j) jac(row, j) = br(s0[j], s1[i]);
      for (int j = 0; j < p3; ++j) jac(row, o_r + j) = (x.transpose() * B[k1[j]].col(s1[i]))(0);
      jac(row, o_v + 2) = -1;
    }
    for (int j = 0; j < p3; ++j, ++row) {  // Nature 1 indifferent on K1.
      const Eigen::VectorXd by = B[k1[j]] * y;
      const Eigen::VectorXd xb = B[k1[j]].transpose() * x;
      f[row] = x.dot(by) - z[o_v + 3];
      for (int i = 0; i < p0; ++i) jac(row, i) = by[s0[i]];
      for (int i = 0; i < p1; ++i) jac(row, o_y + i) = xb[s1[i]];
      jac(row, o_v + 3) = -1;
    }
    const int offsets[4] = {0, o_y, o_q, o_r};
    const int sizes[4] = {p0, p1, p2, p3};
    for (int b = 0; b < 4; ++b, ++row) {  // Distributions sum to 1.
      f[row] = z.segment(offsets[b], sizes[b]).sum() - 1;
      jac.block(row, offsets[b], 1, sizes[b]).setOnes();
    }
  };
  // Start the values at their consistent levels for the uniform point.
  evaluate();
  z[o_v] += f[0];
  z[o_v + 1] += f[p0];
  z[o_v + 2] += f[p0 + p2];
  z[o_v + 3] += f[p0 + p2 + p1];
  constexpr double done = 1e-13;  // Payoffs are scaled to max |entry| <= 1.
  bool converged = false;
  for (int it = 0; it < kNewtonIterations; ++it) {
    evaluate();
    if (f.cwiseAbs().maxCoeff() <= done) {
      converged = true;
      break;
    }
    z -= jac.completeOrthogonalDecomposition().solve(f);
    if (!z.allFinite() || z.cwiseAbs().maxCoeff() > 1e6) return false;  // Diverging.
  }
  if (!converged) {
    evaluate();
    if (!(f.cwiseAbs().maxCoeff() <= 1e-9)) return false;
  }
  unpack();
  out->x = x;
  out->y = y;
  out->q = Eigen::VectorXd::Zero(static_cast<int>(A.size()));
  out->r = Eigen::VectorXd::Zero(static_cast<int>(B.size()));
  for (int j = 0; j < p2; ++j) out->q[k0[j]] = z[o_q + j];
  for (int j = 0; j < p3; ++j) out->r[k1[j]] = z[o_r + j];
  return true;
}

// Clamps rounding-level negatives to zero; false if a real negative probability remains.
bool Normalize(Eigen::VectorXd* p, double tol) {
  if (p->minCoeff() < -tol) return false;
  *p = p->cwiseMax(0.0);
  const double sum = p->sum();
  if (!(sum > 0)) return false;
  *p /= sum;
  return true;
}

// The cheap necessary conditions off the supports: no unused action does better against the
// natures' mixes, no unused nature choice is worse for its agent.
bool OffSupportOk(const StageGame& g, const Profile& p, double tol) {
  const auto& A = g.payoffs[0];
  const auto& B = g.payoffs[1];
  Eigen::MatrixXd aq = Eigen::MatrixXd::Zero(g.rows(), g.cols());
  Eigen::MatrixXd br = aq;
  for (size_t k = 0; k < A.size(); ++k) aq += p.q[k] * A[k];
  for (size_t l = 0; l < B.size(); ++l) br += p.r[l] * B[l];
  const Eigen::VectorXd u0 = aq * p.y, u1 = br.transpose() * p.x;
  const double v0 = p.x.dot(u0), v1 = p.y.dot(u1);
  if (u0.maxCoeff() > v0 + tol || u1.maxCoeff() > v1 + tol) return false;
  for (size_t k = 0; k < A.size(); ++k) {
    if (p.x.dot(A[k] * p.y) < v0 - tol) return false;
  }
  for (size_t l = 0; l < B.size(); ++l) {
    if (p.x.dot(B[l] * p.y) < v1 - tol) return false;
  }
  return true;
}

StageSolution Finish(const StageGame& g, Eigen::VectorXd x, Eigen::VectorXd y, StageMethod method,
                     const Supports& supports) {
  StageSolution s;
  const BestResponse br0 = RobustBestResponse(g, 0, y);
  const BestResponse br1 = RobustBestResponse(g, 1, x);
  s.value = {RobustPayoff(g, 0, x, y), RobustPayoff(g, 1, x, y)};
  s.gain = std::max({0.0, br0.value - s.value[0], br1.value - s.value[1]});
  // The natures' mixes against (x, y): the optimal mixes of each nature in the zero-sum game
  // against its agent at the equilibrium (what makes the agent's strategy a best response).
  s.nature = {br0.nature, br1.nature};
  s.x = std::move(x);
  s.y = std::move(y);
  s.method = method;
  s.supports = supports;
  return s;
}

Supports SupportsOf(const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& q,
                    const Eigen::VectorXd& r) {
  Supports s;
  const Eigen::VectorXd* v[4] = {&x, &y, &q, &r};
  for (int b = 0; b < 4; ++b) {
    for (int k = 0; k < v[b]->size(); ++k) {
      if ((*v[b])[k] > 0) s.mask[b] |= 1u << k;
    }
  }
  return s;
}

// Masks of `size` bits grouped by population count, each group ascending.
std::vector<std::vector<uint32_t>> MasksByCount(int size) {
  std::vector<std::vector<uint32_t>> out(size + 1);
  for (uint32_t mask = 1; mask < (1u << size); ++mask)
    out[__builtin_popcount(mask)].push_back(mask);
  return out;
}

}  // namespace

const char* StageMethodName(StageMethod method) {
  switch (method) {
    case StageMethod::kSingleAgentLp:
      return "single-agent LP";
    case StageMethod::kZeroSumLp:
      return "zero-sum LP";
    case StageMethod::kSupportEnumeration:
      return "support enumeration";
    case StageMethod::kApproximate:
      return "approximate";
  }
  return "?";
}

double RobustPayoff(const StageGame& game, int agent, const Eigen::VectorXd& x,
                    const Eigen::VectorXd& y, int* nature) {
  double best = std::numeric_limits<double>::infinity();
  const auto& list = game.payoffs[agent];
  for (size_t k = 0; k < list.size(); ++k) {
    const double v = x.dot(list[k] * y);
    if (v < best) {
      best = v;
      if (nature != nullptr) *nature = static_cast<int>(k);
    }
  }
  return best;
}

BestResponse RobustBestResponse(const StageGame& game, int agent, const Eigen::VectorXd& other) {
  const auto& list = game.payoffs[agent];
  const int actions = agent == 0 ? game.rows() : game.cols();
  Eigen::MatrixXd g(actions, static_cast<int>(list.size()));
  for (size_t k = 0; k < list.size(); ++k) {
    if (agent == 0) {
      g.col(static_cast<int>(k)) = list[k] * other;
    } else {
      g.col(static_cast<int>(k)) = list[k].transpose() * other;
    }
  }
  const MatrixGameSolution s = SolveMatrixGame(g);
  return {s.value, s.row, s.col};
}

namespace {

// SolveStageGame on a game whose payoffs are scaled to max |entry| = 1, so that every
// tolerance below is absolute (a 1e7-scale game otherwise lost certifiable equilibria to
// Newton's stopping rule).
StageSolution SolveScaled(const StageGame& game, const StageOptions& options,
                          const Supports* hint) {
  const int m = game.rows(), n = game.cols();
  const int c0 = static_cast<int>(game.payoffs[0].size());
  const int c1 = static_cast<int>(game.payoffs[1].size());
  const double tol = options.tolerance;

  if (n == 1 || m == 1) {  // The single-action agent's only strategy is a best response.
    Eigen::VectorXd x = Eigen::VectorXd::Ones(m), y = Eigen::VectorXd::Ones(n);
    if (n == 1) {
      x = RobustBestResponse(game, 0, y).strategy;
    } else {
      y = RobustBestResponse(game, 1, x).strategy;
    }
    StageSolution s = Finish(game, x, y, StageMethod::kSingleAgentLp, {});
    s.supports = SupportsOf(s.x, s.y, s.nature[0], s.nature[1]);
    return s;
  }
  if (c0 == 1 && c1 == 1 &&
      (game.payoffs[0][0] + game.payoffs[1][0]).cwiseAbs().maxCoeff() <= tol) {
    const MatrixGameSolution z = SolveMatrixGame(game.payoffs[0][0]);
    StageSolution s = Finish(game, z.row, z.col, StageMethod::kZeroSumLp, {});
    s.supports = SupportsOf(s.x, s.y, s.nature[0], s.nature[1]);
    return s;
  }

  StageSolution best;
  best.gain = std::numeric_limits<double>::infinity();
  int64_t solves = 0;  // Newton solves so far, against options.max_newton_solves.
  // Returns true when `sup` yields a certified robust equilibrium (stored in `best`).
  auto attempt = [&](const Supports& sup) {
    const bool bilinear =
        __builtin_popcount(sup.mask[2]) > 1 || __builtin_popcount(sup.mask[3]) > 1;
    for (int start = 0; start < (bilinear ? kBilinearStarts : 1); ++start) {
      if (solves >= options.max_newton_solves) return false;
      ++solves;
      Profile p;
      if (!SolveOnSupports(game, sup, start, &p)) continue;
      if (!Normalize(&p.x, 1e-9) || !Normalize(&p.y, 1e-9) || !Normalize(&p.q, 1e-9) ||
          !Normalize(&p.r, 1e-9)) {
        continue;
      }
      if (!OffSupportOk(game, p, tol)) continue;
      StageSolution s = Finish(game, p.x, p.y, StageMethod::kSupportEnumeration, sup);
      if (s.gain <= tol) {
        best = std::move(s);
        best.newton_solves = solves;
        return true;
      }
      if (s.gain < best.gain) best = std::move(s);
    }
    return false;
  };
  if (hint != nullptr && hint->mask[0] < (1u << m) && hint->mask[1] < (1u << n) &&
      hint->mask[2] < (1u << c0) && hint->mask[3] < (1u << c1) &&
      std::all_of(hint->mask.begin(), hint->mask.end(), [](uint32_t v) { return v != 0; }) &&
      attempt(*hint)) {
    return best;
  }
  const auto rows = MasksByCount(m), cols = MasksByCount(n), nat0 = MasksByCount(c0),
             nat1 = MasksByCount(c1);
  // Balanced agent supports first: a nondegenerate bimatrix game (both natures pure) has
  // equilibria only on supports of equal size, so most games end in the first phase.
  for (int phase = 0; phase < 2; ++phase) {
    for (int total = 4; total <= m + n + c0 + c1 && solves < options.max_newton_solves; ++total) {
      for (int a = 1; a <= m; ++a) {
        for (int b = 1; b <= n; ++b) {
          if ((a == b) != (phase == 0)) continue;
          for (int c = 1; c <= c0; ++c) {
            const int d = total - a - b - c;
            if (d < 1 || d > c1) continue;
            for (uint32_t ma : rows[a]) {
              for (uint32_t mb : cols[b]) {
                for (uint32_t mc : nat0[c]) {
                  for (uint32_t md : nat1[d]) {
                    if (solves >= options.max_newton_solves) break;
                    if (attempt(Supports{{ma, mb, mc, md}})) return best;
                  }
                }
              }
            }
          }
        }
      }
    }
  }
  // Nothing certified (a degenerate game, or more candidates than the budget): the least
  // exploitable candidate seen, or uniform play, flagged as approximate.
  StageSolution uniform = Finish(game, Uniform(m), Uniform(n), StageMethod::kApproximate, {});
  if (uniform.gain < best.gain) best = std::move(uniform);
  best.method = StageMethod::kApproximate;
  best.newton_solves = solves;
  return best;
}

}  // namespace

StageSolution SolveStageGame(const StageGame& game, const StageOptions& options,
                             const Supports* hint) {
  double top = 0;
  for (const auto& list : game.payoffs) {
    for (const Eigen::MatrixXd& mat : list) top = std::max(top, mat.cwiseAbs().maxCoeff());
  }
  if (!(top > 0) || top == 1) return SolveScaled(game, options, hint);
  StageGame scaled = game;
  for (auto& list : scaled.payoffs) {
    for (Eigen::MatrixXd& mat : list) mat /= top;
  }
  // Strategies and the natures' mixes do not depend on the scale; values and gain scale.
  StageSolution out = SolveScaled(scaled, options, hint);
  out.value[0] *= top;
  out.value[1] *= top;
  out.gain *= top;
  return out;
}

}  // namespace rmarl::tabular
