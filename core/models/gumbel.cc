#include "core/models/gumbel.h"

#include <torch/torch.h>

namespace rmarl::models {

NoiseSource UniformNoise(at::Generator generator) {
  return [generator](at::IntArrayRef shape) {
    return torch::rand(shape, generator, torch::TensorOptions().dtype(torch::kFloat32));
  };
}

torch::Tensor GumbelSoftmax(const torch::Tensor& logits, const torch::Tensor& u) {
  const torch::Tensor clamped = u.clamp(1e-20, 1.0 - 1.0 / (1 << 24));
  return torch::softmax(logits - torch::log(-torch::log(clamped)), /*dim=*/-1);
}

torch::Tensor GumbelSoftmax(const torch::Tensor& logits, const NoiseSource& noise) {
  return GumbelSoftmax(logits, noise(logits.sizes()));
}

}  // namespace rmarl::models
