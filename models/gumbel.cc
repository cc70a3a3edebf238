#include "models/gumbel.h"

#include <torch/autograd.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

namespace rmarl::models {
namespace {

constexpr float kLow = 1e-20f;
constexpr float kHigh = 1.0f - 1.0f / (1 << 24);

// softmax(logits - log(-log u)) row by row in one pass, and its backward
// (dz = y * (dy - <dy, y>)): the rows are 5 wide, where LibTorch's softmax kernel is slow.
class GumbelSoftmaxFunction : public torch::autograd::Function<GumbelSoftmaxFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& logits,
                               const torch::Tensor& u) {
    const torch::Tensor z = logits.contiguous();
    const torch::Tensor noise = u.contiguous();
    torch::Tensor y = torch::empty_like(z);
    const int64_t width = z.size(-1), rows = width == 0 ? 0 : z.numel() / width;
    const float* zp = z.data_ptr<float>();
    const float* up = noise.data_ptr<float>();
    float* yp = y.data_ptr<float>();
    for (int64_t r = 0; r < rows; ++r) {
      const float* zr = zp + r * width;
      const float* ur = up + r * width;
      float* yr = yp + r * width;
      float top = -INFINITY;
      for (int64_t k = 0; k < width; ++k) {
        yr[k] = zr[k] - std::log(-std::log(std::clamp(ur[k], kLow, kHigh)));
        top = std::max(top, yr[k]);
      }
      float sum = 0;
      for (int64_t k = 0; k < width; ++k) sum += (yr[k] = std::exp(yr[k] - top));
      for (int64_t k = 0; k < width; ++k) yr[k] /= sum;
    }
    ctx->save_for_backward({y});
    return y;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grad_out) {
    const torch::Tensor y = ctx->get_saved_variables()[0];
    const torch::Tensor gy = grad_out[0].contiguous();
    torch::Tensor gz = torch::empty_like(y);
    const int64_t width = y.size(-1), rows = width == 0 ? 0 : y.numel() / width;
    const float* yp = y.data_ptr<float>();
    const float* gp = gy.data_ptr<float>();
    float* out = gz.data_ptr<float>();
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t o = r * width;
      float dot = 0;
      for (int64_t k = 0; k < width; ++k) dot += gp[o + k] * yp[o + k];
      for (int64_t k = 0; k < width; ++k) out[o + k] = yp[o + k] * (gp[o + k] - dot);
    }
    return {gz, torch::Tensor()};
  }
};

}  // namespace

NoiseSource UniformNoise(at::Generator generator) {
  return [generator](at::IntArrayRef shape) {
    return torch::rand(shape, generator, torch::TensorOptions().dtype(torch::kFloat32));
  };
}

torch::Tensor GumbelSoftmax(const torch::Tensor& logits, const torch::Tensor& u) {
  TORCH_CHECK(logits.sizes() == u.sizes(), "GumbelSoftmax: noise of shape ", u.sizes(),
              " for logits of shape ", logits.sizes());
  return GumbelSoftmaxFunction::apply(logits, u);
}

torch::Tensor ReferenceGumbelSoftmax(const torch::Tensor& logits, const torch::Tensor& u) {
  const torch::Tensor clamped = u.clamp(kLow, kHigh);
  return torch::softmax(logits - torch::log(-torch::log(clamped)), /*dim=*/-1);
}

torch::Tensor GumbelSoftmax(const torch::Tensor& logits, const NoiseSource& noise) {
  return GumbelSoftmax(logits, noise(logits.sizes()));
}

}  // namespace rmarl::models
