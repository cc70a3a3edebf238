// The building blocks in core/models: the fused MLP and Gumbel-softmax against LibTorch's
// own ops, the flat Adam and Polyak update, clipping, weight export/import.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>

#include "core/models/gumbel.h"
#include "core/models/networks.h"
#include "core/models/weights.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/testing/status_matchers.h"

namespace rmarl::models {
namespace {

using ::rmarl::testing::StatusIs;
using ::testing::HasSubstr;

TEST(ModelsTest, PerTensorClippingRescalesOnlyTensorsAboveTheNorm) {
  torch::nn::Linear layer(2, 2);
  layer->weight.mutable_grad() = torch::full({2, 2}, 1.0);  // Norm 2.
  layer->bias.mutable_grad() = torch::tensor({0.3, 0.0});   // Norm 0.3.
  ClipGradPerTensor(*layer, 0.5);
  EXPECT_NEAR(layer->weight.grad().norm().item<double>(), 0.5, 1e-6);
  EXPECT_NEAR(layer->weight.grad()[0][0].item<double>(), 0.25, 1e-7);
  EXPECT_NEAR(layer->bias.grad()[0].item<double>(), 0.3, 1e-7);
}

TEST(ModelsTest, GumbelSoftmaxSamplesLieOnTheSimplex) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(3);
  const torch::Tensor logits = torch::randn({1000, 5}, gen) * 3;
  const torch::Tensor s = GumbelSoftmax(logits, UniformNoise(gen));
  EXPECT_GE(s.min().item<float>(), 0.0f);
  EXPECT_LT((s.sum(-1) - 1).abs().max().item<float>(), 1e-6f);
  // Noise matters: samples differ from the plain softmax.
  EXPECT_GT((s - torch::softmax(logits, -1)).abs().max().item<float>(), 0.1f);
  // u = 1/e removes the noise exactly.
  const torch::Tensor fixed = GumbelSoftmax(logits, torch::full({1000, 5}, std::exp(-1.0)));
  EXPECT_LT((fixed - torch::softmax(logits, -1)).abs().max().item<float>(), 1e-6f);
}

TEST(ModelsTest, FusedMlpMatchesLibTorchLayersForwardAndBackward) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(5);
  Mlp net = MakeCentralized(23, 16, Init::kTorchDefault);
  const torch::Tensor x0 = torch::randn({37, 23}, gen);
  const torch::Tensor w = torch::randn({37, 1}, gen);
  std::vector<torch::Tensor> grads[2];
  torch::Tensor input_grad[2], out[2];
  for (int fused = 0; fused < 2; ++fused) {
    net->ZeroGrad();
    const torch::Tensor x = x0.clone().requires_grad_(true);
    out[fused] = fused ? net->forward(x) : net->ReferenceForward(x);
    (out[fused] * w).sum().backward();
    for (const torch::Tensor& p : net->parameters()) grads[fused].push_back(p.grad().clone());
    input_grad[fused] = x.grad();
  }
  EXPECT_TRUE(torch::allclose(out[0], out[1], 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(input_grad[0], input_grad[1], 1e-5, 1e-6));
  ASSERT_EQ(grads[0].size(), 6u);
  for (size_t k = 0; k < grads[0].size(); ++k) {
    EXPECT_TRUE(torch::allclose(grads[0][k], grads[1][k], 1e-5, 1e-6)) << "parameter " << k;
    EXPECT_GT(grads[1][k].abs().sum().item<float>(), 0.0f) << "parameter " << k;
  }
  // The gradients live in the flat buffer; without grad mode the same values come out.
  EXPECT_TRUE(torch::equal(net->flat_grad().narrow(0, 0, 16 * 23), grads[1][0].reshape({-1})));
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::allclose(net->forward(x0), out[1]));
}

TEST(ModelsTest, FusedGumbelSoftmaxMatchesLibTorchOpsForwardAndBackward) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(6);
  const torch::Tensor logits0 = torch::randn({64, 5}, gen) * 2;
  const torch::Tensor u = torch::rand({64, 5}, gen);
  const torch::Tensor w = torch::randn({64, 5}, gen);
  torch::Tensor y[2], g[2];
  for (int fused = 0; fused < 2; ++fused) {
    const torch::Tensor logits = logits0.clone().requires_grad_(true);
    y[fused] = fused ? GumbelSoftmax(logits, u) : ReferenceGumbelSoftmax(logits, u);
    (y[fused] * w).sum().backward();
    g[fused] = logits.grad();
  }
  EXPECT_TRUE(torch::allclose(y[0], y[1], 1e-5, 1e-7));
  EXPECT_TRUE(torch::allclose(g[0], g[1], 1e-5, 1e-6));
  EXPECT_GT(g[1].abs().sum().item<float>(), 0.0f);
}

TEST(ModelsTest, FlatAdamFollowsTheAdamUpdateAndSoftUpdateIsPolyak) {
  Mlp net = MakeActor(3, 4, Init::kGlorotUniform);
  const torch::Tensor start = net->flat().clone();
  // Gradient g constant: after one step each weight moves by lr * g / (|g| + eps') = lr * sign(g).
  net->flat_grad().fill_(0.25);
  FlatAdam adam(net, /*lr=*/0.01);
  adam.Step();
  EXPECT_TRUE(torch::allclose(net->flat(), start - 0.01, 1e-5, 1e-6));
  EXPECT_EQ(adam.steps(), 1);
  // Second step, gradient -0.25: m = 0.9*0.025 - 0.025 = -0.0025, v = 0.999*6.25e-5 + 6.25e-5
  // * 0.001; with the bias corrections the step is lr * (m/0.19) / sqrt(v/0.001999).
  net->flat_grad().fill_(-0.25);
  adam.Step();
  const double m = (0.9 * 0.025 - 0.1 * 0.25) / (1 - 0.81);
  const double v = (0.999 * 0.001 * 0.0625 + 0.001 * 0.0625) / (1 - 0.999 * 0.999);
  EXPECT_TRUE(torch::allclose(net->flat(), start - 0.01 - 0.01 * m / std::sqrt(v), 1e-5, 1e-6));
  // State round-trip; a state of another size is refused.
  FlatAdam other(net, 0.01);
  EXPECT_TRUE(other.SetState(adam.State()));
  EXPECT_EQ(other.steps(), 2);
  FlatAdam small(MakeActor(2, 4, Init::kGlorotUniform), 0.01);
  EXPECT_FALSE(small.SetState(adam.State()));

  Mlp target = MakeActor(3, 4, Init::kGlorotUniform);
  const torch::Tensor before = target->flat().clone();
  SoftUpdate(*net, *target, 0.01);
  EXPECT_TRUE(torch::allclose(target->flat(), before * 0.99 + net->flat() * 0.01, 1e-6, 1e-7));
  // The module's own parameters are views of the flat buffer.
  EXPECT_EQ(target->parameters()[0].data_ptr<float>(), target->flat().data_ptr<float>());
}

TEST(ModelsTest, WeightsRoundTripExactlyAndBadTensorsAreRejectedWhole) {
  Mlp a = MakeActor(18, 64, Init::kGlorotUniform);
  Mlp b = MakeActor(18, 64, Init::kGlorotUniform);
  NamedTensors tensors;
  ExportWeights(*a, "agent0.policy", &tensors);
  EXPECT_EQ(tensors.size(), 6);
  EXPECT_EQ(tensors[0].name(), "agent0.policy.fc1.weight");
  ASSERT_TRUE(ImportWeights(tensors, "agent0.policy", *b).ok());
  const torch::Tensor x = torch::randn({7, 18});
  EXPECT_TRUE(torch::equal(a->forward(x), b->forward(x)));

  Mlp c = MakeActor(18, 64, Init::kGlorotUniform);
  const torch::Tensor before = c->forward(x);
  NamedTensors missing = tensors;
  missing.RemoveLast();
  EXPECT_THAT(
      ImportWeights(missing, "agent0.policy", *c),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("agent0.policy.out.bias is missing")));
  NamedTensors wrong = tensors;
  wrong[0].set_shape(1, 17);
  EXPECT_THAT(ImportWeights(wrong, "agent0.policy", *c),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("agent0.policy.fc1.weight has shape [64, 17]")));
  NamedTensors nan = tensors;
  const float bad = std::nanf("");
  std::memcpy(nan[3].mutable_data()->data(), &bad, 4);
  EXPECT_THAT(ImportWeights(nan, "agent0.policy", *c),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("fc2.bias value 0")));
  EXPECT_TRUE(torch::equal(c->forward(x), before));  // Nothing was half-loaded.
}

}  // namespace
}  // namespace rmarl::models
