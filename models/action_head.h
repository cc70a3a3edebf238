// An agent's action head: how its actor's outputs z become the action vector the env gets and
// the critics see, in the two action spaces of rmarl.v1.ActionSpace.
//   kCategorical (DISCRETE): one softmax per action part; training and exploration use
//     Gumbel-softmax samples (models/gumbel.h), evaluation the plain softmax.
//   kBox (CONTINUOUS, Box(0, 1, width)): the deterministic squash y = sigmoid(z), which the
//     critic differentiates through (DDPG's deterministic policy gradient); exploration adds
//     N(0, sigma^2) elementwise and clips to the box (TD3's Gaussian exploration, Fujimoto et
//     al. 2018, in place of DDPG's Ornstein-Uhlenbeck noise).
#ifndef RMARL_MODELS_ACTION_HEAD_H_
#define RMARL_MODELS_ACTION_HEAD_H_

#include <ATen/core/Generator.h>
#include <torch/types.h>

#include <cstdint>

#include "models/gumbel.h"

namespace rmarl::models {

enum class ActionKind { kCategorical, kBox };

struct ActionSpec {
  ActionKind kind = ActionKind::kCategorical;
  ActionParts parts;  // Widths in order; a box is one vector of their sum.
  int64_t width() const {
    int64_t w = 0;
    for (int64_t p : parts) w += p;
    return w;
  }
  bool box() const { return kind == ActionKind::kBox; }
};

// The box's squash over n contiguous values, y = 1 / (1 + exp(-z)), and its backward,
// gz = gy * y * (1 - y).
void SquashRows(const float* z, int64_t n, float* y);
void SquashBackwardRows(const float* y, const float* gy, int64_t n, float* gz);

// The learner's row kernels over [rows x width] buffers, without autograd: categorical, the
// per-part Gumbel-softmax of z with uniform noise u (plain softmax when u is null); box, the
// squash (u is not read). And the backward of either.
void ActionRows(const ActionSpec& spec, const float* z, const float* u, int64_t rows, float* y);
void ActionBackwardRows(const ActionSpec& spec, const float* y, const float* gy, int64_t rows,
                        float* gz);

// Tensor versions over the last dimension (with autograd). The deterministic action: the
// per-part softmax, or the squash.
torch::Tensor DeterministicAction(const torch::Tensor& logits, const ActionSpec& spec);
// The exploring action: a Gumbel-softmax sample with `uniform`'s noise, or
// clip(sigmoid(z) + sigma * N(0, 1), 0, 1) with the normal draws from `gaussian`.
torch::Tensor ExploringAction(const torch::Tensor& logits, const ActionSpec& spec,
                              const NoiseSource& uniform, at::Generator gaussian, double sigma);

// Sigma after `step` env steps of the linear schedule (rmarl.v1.ExplorationConfig): from
// `start` to `final` over `decay_steps` steps, then `final`; `start` throughout when
// decay_steps is 0.
double NoiseScaleAt(double start, double final, int64_t decay_steps, int64_t step);

}  // namespace rmarl::models

#endif  // RMARL_MODELS_ACTION_HEAD_H_
