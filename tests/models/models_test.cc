// The building blocks in core/models: clipping, Gumbel-softmax, weight export/import.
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
