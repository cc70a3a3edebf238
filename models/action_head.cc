#include "models/action_head.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

namespace rmarl::models {

void SquashRows(const float* z, int64_t n, float* y) {
  for (int64_t k = 0; k < n; ++k) y[k] = 1.0f / (1.0f + std::exp(-z[k]));
}

void SquashBackwardRows(const float* y, const float* gy, int64_t n, float* gz) {
  for (int64_t k = 0; k < n; ++k) gz[k] = gy[k] * y[k] * (1.0f - y[k]);
}

void ActionRows(const ActionSpec& spec, const float* z, const float* u, int64_t rows, float* y) {
  if (spec.box()) {
    SquashRows(z, rows * spec.width(), y);
  } else {
    GumbelSoftmaxRows(z, u, rows, spec.parts, y);
  }
}

void ActionBackwardRows(const ActionSpec& spec, const float* y, const float* gy, int64_t rows,
                        float* gz) {
  if (spec.box()) {
    SquashBackwardRows(y, gy, rows * spec.width(), gz);
  } else {
    SoftmaxBackwardRows(y, gy, rows, spec.parts, gz);
  }
}

torch::Tensor DeterministicAction(const torch::Tensor& logits, const ActionSpec& spec) {
  if (!spec.box()) return Softmax(logits, spec.parts);
  TORCH_CHECK(logits.size(-1) == spec.width(), "DeterministicAction: logits of width ",
              logits.size(-1), " for a box of width ", spec.width());
  return torch::sigmoid(logits);
}

torch::Tensor ExploringAction(const torch::Tensor& logits, const ActionSpec& spec,
                              const NoiseSource& uniform, at::Generator gaussian, double sigma) {
  if (!spec.box()) return GumbelSoftmax(logits, uniform, spec.parts);
  const torch::Tensor mu = DeterministicAction(logits, spec);
  if (sigma == 0) return mu;
  const torch::Tensor n = torch::randn(mu.sizes(), gaussian, mu.options());
  return (mu + sigma * n).clamp(0.0, 1.0);
}

double NoiseScaleAt(double start, double final, int64_t decay_steps, int64_t step) {
  if (decay_steps <= 0) return start;
  if (step >= decay_steps) return final;
  const double f = static_cast<double>(std::max<int64_t>(step, 0)) / static_cast<double>(decay_steps);
  return start + (final - start) * f;
}

}  // namespace rmarl::models
