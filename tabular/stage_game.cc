#include "tabular/stage_game.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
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
// The equations of SolveOnSupports over z = (x on S0, y on S1, q on K0, r on K1, the four
// values), with their residual f and Jacobian.
class SupportSystem {
 public:
  SupportSystem(const StageGame& g, const Supports& sup)
      : g_(g),
        A_(g.payoffs[0]),
        B_(g.payoffs[1]),
        s0_(Members(sup.mask[0])),
        s1_(Members(sup.mask[1])),
        k0_(Members(sup.mask[2])),
        k1_(Members(sup.mask[3])),
        p0_(static_cast<int>(s0_.size())),
        p1_(static_cast<int>(s1_.size())),
        p2_(static_cast<int>(k0_.size())),
        p3_(static_cast<int>(k1_.size())),
        o_y_(p0_),
        o_q_(p0_ + p1_),
        o_r_(o_q_ + p2_),
        o_v_(o_r_ + p3_),
        d_(o_v_ + 4),
        z_(Eigen::VectorXd::Zero(d_)),
        x_(g.rows()),
        y_(g.cols()),
        f_(d_),
        jac_(d_, d_) {}

  // The uniform point (start 0) or a fixed pseudo-random one, with the values at their
  // consistent levels for it.
  void Start(int start) {
    std::mt19937_64 rng(0x9e3779b97f4a7c15ull * static_cast<uint64_t>(start + 1));
    const int offsets[4] = {0, o_y_, o_q_, o_r_};
    const int sizes[4] = {p0_, p1_, p2_, p3_};
    for (int b = 0; b < 4; ++b) {
      for (int j = 0; j < sizes[b]; ++j) {
        z_[offsets[b] + j] =
            start == 0 ? 1.0 : 0.05 + static_cast<double>(rng() >> 11) * 0x1.0p-53;
      }
      z_.segment(offsets[b], sizes[b]) /= z_.segment(offsets[b], sizes[b]).sum();
    }
    Evaluate();
    z_[o_v_] += f_[0];
    z_[o_v_ + 1] += f_[p0_];
    z_[o_v_ + 2] += f_[p0_ + p2_];
    z_[o_v_ + 3] += f_[p0_ + p2_ + p1_];
  }

  // Newton's method with minimum-norm steps; false when it diverges or does not converge.
  bool Solve() {
    constexpr double done = 1e-13;  // Payoffs are scaled to max |entry| <= 1.
    for (int it = 0; it < kNewtonIterations; ++it) {
      Evaluate();
      if (f_.cwiseAbs().maxCoeff() <= done) return true;
      z_ -= jac_.completeOrthogonalDecomposition().solve(f_);
      if (!z_.allFinite() || z_.cwiseAbs().maxCoeff() > 1e6) return false;  // Diverging.
    }
    Evaluate();
    return f_.cwiseAbs().maxCoeff() <= 1e-9;
  }

  void Read(Profile* out) {
    Unpack();
    out->x = x_;
    out->y = y_;
    out->q = Eigen::VectorXd::Zero(static_cast<int>(A_.size()));
    out->r = Eigen::VectorXd::Zero(static_cast<int>(B_.size()));
    for (int j = 0; j < p2_; ++j) out->q[k0_[j]] = z_[o_q_ + j];
    for (int j = 0; j < p3_; ++j) out->r[k1_[j]] = z_[o_r_ + j];
  }

 private:
  void Unpack() {
    x_.setZero();
    y_.setZero();
    for (int j = 0; j < p0_; ++j) x_[s0_[j]] = z_[j];
    for (int j = 0; j < p1_; ++j) y_[s1_[j]] = z_[o_y_ + j];
  }

  void Evaluate() {
    Unpack();
    f_.setZero();
    jac_.setZero();
    Eigen::MatrixXd aq = Eigen::MatrixXd::Zero(g_.rows(), g_.cols());
    Eigen::MatrixXd br = Eigen::MatrixXd::Zero(g_.rows(), g_.cols());
    for (int j = 0; j < p2_; ++j) aq += z_[o_q_ + j] * A_[k0_[j]];
    for (int j = 0; j < p3_; ++j) br += z_[o_r_ + j] * B_[k1_[j]];
    int row = 0;
    EvaluateAgent0(aq, &row);
    EvaluateNature(A_, k0_, o_v_ + 1, &row);
    EvaluateAgent1(br, &row);
    EvaluateNature(B_, k1_, o_v_ + 3, &row);
    const int offsets[4] = {0, o_y_, o_q_, o_r_};
    const int sizes[4] = {p0_, p1_, p2_, p3_};
    for (int b = 0; b < 4; ++b, ++row) {  // Distributions sum to 1.
      f_[row] = z_.segment(offsets[b], sizes[b]).sum() - 1;
      jac_.block(row, offsets[b], 1, sizes[b]).setOnes();
    }
  }

  // Agent 0 indifferent on S0 against sum_k q_k A_k y.
  void EvaluateAgent0(const Eigen::MatrixXd& aq, int* row) {
    const Eigen::VectorXd aqy = aq * y_;
    for (int i = 0; i < p0_; ++i, ++*row) {
      f_[*row] = aqy[s0_[i]] - z_[o_v_];
      for (int j = 0; j < p1_; ++j) jac_(*row, o_y_ + j) = aq(s0_[i], s1_[j]);
      for (int j = 0; j < p2_; ++j) jac_(*row, o_q_ + j) = (A_[k0_[j]].row(s0_[i]) * y_)(0);
      jac_(*row, o_v_) = -1;
    }
  }

  // Agent 1 indifferent on S1 against sum_l r_l B_l' x.
  void EvaluateAgent1(const Eigen::MatrixXd& br, int* row) {
    const Eigen::VectorXd brx = br.transpose() * x_;
    for (int i = 0; i < p1_; ++i, ++*row) {
      f_[*row] = brx[s1_[i]] - z_[o_v_ + 2];
      for (int j = 0; j < p0_; ++j) jac_(*row, j) = br(s0_[j], s1_[i]);
      for (int j = 0; j < p3_; ++j) {
        jac_(*row, o_r_ + j) = (x_.transpose() * B_[k1_[j]].col(s1_[i]))(0);
      }
      jac_(*row, o_v_ + 2) = -1;
    }
  }

  // A nature indifferent on its support K over x' M_k y; its value is z[value].
  void EvaluateNature(const std::vector<Eigen::MatrixXd>& M, const std::vector<int>& K, int value,
                      int* row) {
    for (size_t j = 0; j < K.size(); ++j, ++*row) {
      const Eigen::VectorXd my = M[K[j]] * y_;
      const Eigen::VectorXd xm = M[K[j]].transpose() * x_;
      f_[*row] = x_.dot(my) - z_[value];
      for (int i = 0; i < p0_; ++i) jac_(*row, i) = my[s0_[i]];
      for (int i = 0; i < p1_; ++i) jac_(*row, o_y_ + i) = xm[s1_[i]];
      jac_(*row, value) = -1;
    }
  }

  const StageGame& g_;
  const std::vector<Eigen::MatrixXd>& A_;
  const std::vector<Eigen::MatrixXd>& B_;
  const std::vector<int> s0_, s1_, k0_, k1_;
  const int p0_, p1_, p2_, p3_;
  const int o_y_, o_q_, o_r_, o_v_, d_;
  Eigen::VectorXd z_, x_, y_, f_;
  Eigen::MatrixXd jac_;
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
  SupportSystem system(g, sup);
  system.Start(start);
  if (!system.Solve()) return false;
  system.Read(out);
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
// The games with a closed form: one agent with a single action (the other's robust best
// response), or zero-sum with pure natures (the matrix game's LP).
std::optional<StageSolution> SolveClosedForm(const StageGame& game, double tol) {
  const int m = game.rows(), n = game.cols();
  std::optional<StageSolution> s;
  if (n == 1 || m == 1) {  // The single-action agent's only strategy is a best response.
    Eigen::VectorXd x = Eigen::VectorXd::Ones(m), y = Eigen::VectorXd::Ones(n);
    if (n == 1) {
      x = RobustBestResponse(game, 0, y).strategy;
    } else {
      y = RobustBestResponse(game, 1, x).strategy;
    }
    s = Finish(game, x, y, StageMethod::kSingleAgentLp, {});
  } else if (game.payoffs[0].size() == 1 && game.payoffs[1].size() == 1 &&
             (game.payoffs[0][0] + game.payoffs[1][0]).cwiseAbs().maxCoeff() <= tol) {
    const MatrixGameSolution z = SolveMatrixGame(game.payoffs[0][0]);
    s = Finish(game, z.row, z.col, StageMethod::kZeroSumLp, {});
  }
  if (s.has_value()) s->supports = SupportsOf(s->x, s->y, s->nature[0], s->nature[1]);
  return s;
}

// Support enumeration: candidate supports (the hint first), each solved on its supports and
// certified, within options.max_newton_solves Newton solves.
class SupportSearch {
 public:
  SupportSearch(const StageGame& game, const StageOptions& options)
      : game_(game),
        options_(options),
        m_(game.rows()),
        n_(game.cols()),
        c0_(static_cast<int>(game.payoffs[0].size())),
        c1_(static_cast<int>(game.payoffs[1].size())) {
    best_.gain = std::numeric_limits<double>::infinity();
  }

  StageSolution Run(const Supports* hint) {
    if (hint != nullptr && Fits(*hint) && Attempt(*hint)) return best_;
    if (Enumerate()) return best_;
    // Nothing certified (a degenerate game, or more candidates than the budget): the least
    // exploitable candidate seen, or uniform play, flagged as approximate.
    StageSolution uniform =
        Finish(game_, Uniform(m_), Uniform(n_), StageMethod::kApproximate, {});
    if (uniform.gain < best_.gain) best_ = std::move(uniform);
    best_.method = StageMethod::kApproximate;
    best_.newton_solves = solves_;
    return best_;
  }

 private:
  bool Fits(const Supports& s) const {
    return s.mask[0] < (1u << m_) && s.mask[1] < (1u << n_) && s.mask[2] < (1u << c0_) &&
           s.mask[3] < (1u << c1_) &&
           std::all_of(s.mask.begin(), s.mask.end(), [](uint32_t v) { return v != 0; });
  }

  bool budget_left() const { return solves_ < options_.max_newton_solves; }

  // True when `sup` yields a certified robust equilibrium (then in best_).
  bool Attempt(const Supports& sup) {
    const double tol = options_.tolerance;
    const bool bilinear =
        __builtin_popcount(sup.mask[2]) > 1 || __builtin_popcount(sup.mask[3]) > 1;
    for (int start = 0; start < (bilinear ? kBilinearStarts : 1); ++start) {
      if (!budget_left()) return false;
      ++solves_;
      Profile p;
      if (!SolveOnSupports(game_, sup, start, &p)) continue;
      if (!Normalize(&p.x, 1e-9) || !Normalize(&p.y, 1e-9) || !Normalize(&p.q, 1e-9) ||
          !Normalize(&p.r, 1e-9)) {
        continue;
      }
      if (!OffSupportOk(game_, p, tol)) continue;
      StageSolution s = Finish(game_, p.x, p.y, StageMethod::kSupportEnumeration, sup);
      if (s.gain <= tol) {
        best_ = std::move(s);
        best_.newton_solves = solves_;
        return true;
      }
      if (s.gain < best_.gain) best_ = std::move(s);
    }
    return false;
  }

  // Balanced agent supports first: a nondegenerate bimatrix game (both natures pure) has
  // equilibria only on supports of equal size, so most games end in the first phase. Within
  // a phase, by total support size.
  bool Enumerate() {
    const auto rows = MasksByCount(m_), cols = MasksByCount(n_), nat0 = MasksByCount(c0_),
               nat1 = MasksByCount(c1_);
    for (int phase = 0; phase < 2; ++phase) {
      for (int total = 4; total <= m_ + n_ + c0_ + c1_ && budget_left(); ++total) {
        for (int a = 1; a <= m_; ++a) {
          for (int b = 1; b <= n_; ++b) {
            if ((a == b) != (phase == 0)) continue;
            for (int c = 1; c <= c0_; ++c) {
              const int d = total - a - b - c;
              if (d < 1 || d > c1_) continue;
              if (TryAll(rows[a], cols[b], nat0[c], nat1[d])) return true;
            }
          }
        }
      }
    }
    return false;
  }

  template <typename Masks>
  bool TryAll(const Masks& ra, const Masks& cb, const Masks& nc, const Masks& nd) {
    for (uint32_t ma : ra) {
      for (uint32_t mb : cb) {
        for (uint32_t mc : nc) {
          for (uint32_t md : nd) {
            if (!budget_left()) return false;
            if (Attempt(Supports{{ma, mb, mc, md}})) return true;
          }
        }
      }
    }
    return false;
  }

  const StageGame& game_;
  const StageOptions& options_;
  const int m_, n_, c0_, c1_;
  StageSolution best_;
  int64_t solves_ = 0;  // Newton solves so far, against options.max_newton_solves.
};

StageSolution SolveScaled(const StageGame& game, const StageOptions& options,
                          const Supports* hint) {
  if (std::optional<StageSolution> s = SolveClosedForm(game, options.tolerance)) return *s;
  return SupportSearch(game, options).Run(hint);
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
