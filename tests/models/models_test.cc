// The building blocks in models/: the fused MLP and Gumbel-softmax against LibTorch's
// own ops, the flat Adam and Polyak update, clipping, weight export/import.
#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "models/action_head.h"
#include "models/dense.h"
#include "models/gumbel.h"
#include "models/networks.h"
#include "models/weights.h"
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

// Writes grad[k] = value(tensor index, k) into every gradient view of a flat-buffer Mlp.
template <typename F>
void SetGrads(MlpImpl& net, F value) {
  torch::NoGradGuard no_grad;
  int t = 0;
  for (torch::Tensor& p : net.parameters()) {
    torch::Tensor g = p.mutable_grad().view({-1});
    for (int64_t k = 0; k < g.numel(); ++k) g[k] = value(t, k);
    ++t;
  }
}

std::vector<std::vector<double>> Grads(MlpImpl& net) {
  std::vector<std::vector<double>> out;
  for (const torch::Tensor& p : net.parameters()) {
    const torch::Tensor g = p.grad().to(torch::kFloat64).contiguous().view({-1});
    out.emplace_back(g.data_ptr<double>(), g.data_ptr<double>() + g.numel());
  }
  return out;
}

// The flat-buffer path training uses (ClipGradPerTensor(MlpImpl&)), against a hand
// computation: each tensor whose own L2 norm exceeds the bound is scaled to it, the others
// are untouched.
TEST(ModelsTest, PerTensorClippingOfTheFlatBuffersMatchesAHandComputation) {
  Mlp net = MakeActor(3, 4, Init::kGlorotUniform);
  // Tensor t holds (t + 1) * 0.01 * (k + 1) * (-1)^k: fc1's weight (norm 0.255) and bias stay
  // below 0.5, fc2's weight (1.16) and out's weight (2.68) are clipped.
  auto value = [](int t, int64_t k) { return (t + 1) * 0.01 * (k + 1) * (k % 2 ? -1.0 : 1.0); };
  SetGrads(*net, value);
  const auto before = Grads(*net);
  ClipGradPerTensor(*net, 0.5);
  const auto after = Grads(*net);
  int clipped = 0, kept = 0;
  for (size_t t = 0; t < before.size(); ++t) {
    double norm2 = 0;
    for (double g : before[t]) norm2 += g * g;
    const double norm = std::sqrt(norm2);
    const double scale = norm > 0.5 ? 0.5 / norm : 1.0;
    (norm > 0.5 ? clipped : kept) += 1;
    for (size_t k = 0; k < before[t].size(); ++k) {
      EXPECT_NEAR(after[t][k], before[t][k] * scale, 1e-6) << "tensor " << t << " entry " << k;
    }
  }
  EXPECT_GT(clipped, 0);
  EXPECT_GT(kept, 0);
}

TEST(ModelsTest, GlobalNormClippingOfTheFlatBuffersMatchesAHandComputation) {
  Mlp net = MakeCentralized(6, 4, Init::kTorchDefault);
  SetGrads(*net, [](int t, int64_t k) { return 0.05 * (t + 1) - 0.01 * k; });
  const auto before = Grads(*net);
  double norm2 = 0;
  for (const auto& t : before) {
    for (double g : t) norm2 += g * g;
  }
  const double norm = std::sqrt(norm2);
  ASSERT_GT(norm, 0.5);
  ClipGradGlobalNorm(*net, 0.5);
  const auto after = Grads(*net);
  for (size_t t = 0; t < before.size(); ++t) {
    for (size_t k = 0; k < before[t].size(); ++k) {
      EXPECT_NEAR(after[t][k], before[t][k] * 0.5 / norm, 1e-6);
    }
  }
  // Below the bound nothing changes.
  SetGrads(*net, [](int, int64_t) { return 1e-3; });
  ClipGradGlobalNorm(*net, 0.5);
  for (const auto& t : Grads(*net)) {
    for (double g : t) EXPECT_NEAR(g, 1e-3, 1e-9);
  }
}

// openai-tf: Glorot-uniform weights, |w| <= sqrt(6 / (fan_in + fan_out)), zero biases.
// robust-marl-pytorch: PyTorch's Linear default, weights and biases in +-1/sqrt(fan_in).
TEST(ModelsTest, InitializationStaysWithinEachSchemesBounds) {
  torch::manual_seed(5);
  for (Init init : {Init::kGlorotUniform, Init::kTorchDefault}) {
    Mlp net = MakeCentralized(69, 64, init);
    for (const auto& item : net->named_parameters()) {
      const torch::Tensor& p = item.value();
      const std::string layer = item.key().substr(0, item.key().find('.'));
      const torch::Tensor& w = net->named_parameters()[layer + ".weight"];
      const double fan_in = static_cast<double>(w.size(1)),
                   fan_out = static_cast<double>(w.size(0));
      const bool bias = item.key() == layer + ".bias";
      const double bound = init == Init::kTorchDefault ? 1.0 / std::sqrt(fan_in)
                           : bias                      ? 0.0
                                                       : std::sqrt(6.0 / (fan_in + fan_out));
      const double max_abs = p.abs().max().item<double>();
      EXPECT_LE(max_abs, bound + 1e-7) << item.key();
      if (bound > 0 && p.numel() >= 64) {
        EXPECT_GT(max_abs, 0.8 * bound) << item.key() << ": the whole range is used";
      }
    }
  }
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

TEST(ModelsTest, GemmMatchesTorchForEveryTransposeAndStride) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(8);
  const int64_t m = 7, n = 5, k = 11;
  for (int ta = 0; ta < 2; ++ta) {
    for (int tb = 0; tb < 2; ++tb) {
      // Stored as op(X)^T when transposed, inside wider rows (stride 3 more than needed).
      const torch::Tensor a = torch::randn({ta ? k : m, (ta ? m : k) + 3}, gen);
      const torch::Tensor b = torch::randn({tb ? n : k, (tb ? k : n) + 3}, gen);
      torch::Tensor c = torch::randn({m, n + 2}, gen);
      const torch::Tensor a_used = a.narrow(1, 0, ta ? m : k), b_used = b.narrow(1, 0, tb ? k : n);
      const torch::Tensor expected = 0.5 * c.narrow(1, 0, n) +
                                     2.0 * torch::mm(ta ? a_used.t() : a_used, tb ? b_used.t() : b_used);
      const torch::Tensor pad = c.narrow(1, n, 2).clone();
      Gemm(ta, tb, m, n, k, 2.0f, a.data_ptr<float>(), a.size(1), b.data_ptr<float>(), b.size(1),
           0.5f, c.data_ptr<float>(), c.size(1));
      EXPECT_TRUE(torch::allclose(c.narrow(1, 0, n), expected, 1e-5, 1e-5)) << ta << tb;
      EXPECT_TRUE(torch::equal(c.narrow(1, n, 2), pad)) << "wrote outside C's columns";
    }
  }
}

TEST(ModelsTest, DenseMlpPassesMatchAutogradThroughLibTorchLayers) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(9);
  Mlp net = MakeActor(23, 16, Init::kTorchDefault, /*action_dim=*/3);
  // The input sits in rows of 26 floats (like a column block of a wider joint input).
  const torch::Tensor wide = torch::randn({37, 26}, gen);
  const torch::Tensor x = wide.narrow(1, 0, 23).clone().requires_grad_(true);
  const torch::Tensor gy = torch::randn({37, 3}, gen);
  net->ZeroGrad();
  const torch::Tensor out = net->ReferenceForward(x);
  (out * gy).sum().backward();
  const torch::Tensor grads = net->flat_grad().clone();
  const torch::Tensor input_grad = x.grad().clone();

  MlpTape tape;
  torch::Tensor y = torch::empty({37, 3});
  MlpForward(*net, wide.data_ptr<float>(), 26, 37, y.data_ptr<float>(), &tape);
  EXPECT_TRUE(torch::allclose(y, out, 1e-5, 1e-6));
  // Input columns 5..8 only, and the weights' gradients written over whatever was there.
  net->flat_grad().fill_(7.0f);
  torch::Tensor gx = torch::full({37, 4}, 3.0f);
  MlpBackward(*net, tape, gy.data_ptr<float>(), /*weights=*/true, 5, 4, gx.data_ptr<float>());
  EXPECT_TRUE(torch::allclose(net->flat_grad(), grads, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(gx, input_grad.narrow(1, 5, 4), 1e-5, 1e-6));
  EXPECT_GT(gx.abs().sum().item<float>(), 0.0f);
  // Without weights the flat gradients stay as they are.
  net->flat_grad().fill_(7.0f);
  MlpBackward(*net, tape, gy.data_ptr<float>(), /*weights=*/false, 0, 23, nullptr);
  EXPECT_TRUE(torch::equal(net->flat_grad(), torch::full_like(grads, 7.0f)));
  EXPECT_THROW(MlpBackward(*net, tape, gy.data_ptr<float>(), false, 20, 4, gx.data_ptr<float>()),
               std::out_of_range);
}

TEST(ModelsTest, SoftmaxRowKernelsMatchLibTorchSoftmaxAndItsBackward) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(10);
  const torch::Tensor z = (3 * torch::randn({9, 5}, gen)).requires_grad_(true);
  const torch::Tensor gy = torch::randn({9, 5}, gen);
  const torch::Tensor expected = torch::softmax(z, -1);
  (expected * gy).sum().backward();
  const torch::Tensor zc = z.detach().contiguous();
  torch::Tensor y = torch::empty({9, 5}), gz = torch::empty({9, 5});
  GumbelSoftmaxRows(zc.data_ptr<float>(), nullptr, 9, 5, y.data_ptr<float>());
  SoftmaxBackwardRows(y.data_ptr<float>(), gy.data_ptr<float>(), 9, 5, gz.data_ptr<float>());
  EXPECT_TRUE(torch::allclose(y, expected, 1e-5, 1e-7));
  EXPECT_TRUE(torch::allclose(gz, z.grad(), 1e-5, 1e-6));
}

// An action of parts (movement 5, communication 3): each part its own softmax, in the row
// kernels and in the tensor version, against LibTorch's softmax of each slice.
TEST(ModelsTest, EachActionPartIsItsOwnSoftmax) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(14);
  const ActionParts parts = {5, 3};
  const torch::Tensor z = (3 * torch::randn({9, 8}, gen)).requires_grad_(true);
  const torch::Tensor gy = torch::randn({9, 8}, gen);
  const torch::Tensor expected =
      torch::cat({torch::softmax(z.narrow(1, 0, 5), -1), torch::softmax(z.narrow(1, 5, 3), -1)}, 1);
  (expected * gy).sum().backward();
  const torch::Tensor zc = z.detach().contiguous();
  torch::Tensor y = torch::empty({9, 8}), gz = torch::empty({9, 8});
  GumbelSoftmaxRows(zc.data_ptr<float>(), nullptr, 9, parts, y.data_ptr<float>());
  SoftmaxBackwardRows(y.data_ptr<float>(), gy.data_ptr<float>(), 9, parts, gz.data_ptr<float>());
  EXPECT_TRUE(torch::allclose(y, expected, 1e-5, 1e-7));
  EXPECT_TRUE(torch::allclose(gz, z.grad(), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(Softmax(zc, parts), expected, 1e-5, 1e-7));
  // Gumbel: the same uniform draws per part as ReferenceGumbelSoftmax of each slice.
  const torch::Tensor u = torch::rand({9, 8}, gen);
  const NoiseSource fixed = [&](at::IntArrayRef) { return u; };
  const torch::Tensor sampled = GumbelSoftmax(zc, fixed, parts);
  const torch::Tensor want = torch::cat({ReferenceGumbelSoftmax(zc.narrow(1, 0, 5), u.narrow(1, 0, 5)),
                                         ReferenceGumbelSoftmax(zc.narrow(1, 5, 3), u.narrow(1, 5, 3))},
                                        1);
  EXPECT_TRUE(torch::allclose(sampled, want, 1e-5, 1e-7));
  EXPECT_TRUE(torch::allclose(sampled.narrow(1, 5, 3).sum(1), torch::ones({9}), 1e-5, 1e-6));
  // One part is the plain kernel, bit for bit.
  const torch::Tensor u5 = u.narrow(1, 0, 5).contiguous(), z5 = zc.narrow(1, 0, 5).contiguous();
  const NoiseSource fixed5 = [&](at::IntArrayRef) { return u5; };
  EXPECT_TRUE(torch::equal(GumbelSoftmax(z5, fixed5, {5}), GumbelSoftmax(z5, u5)));
}

// The box head: the squash kernel against LibTorch's sigmoid and its autograd backward, and
// the row kernels dispatching on the kind.
TEST(ModelsTest, SquashRowKernelsMatchLibTorchSigmoidAndItsBackward) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(31);
  const torch::Tensor z = (torch::randn({6, 8}, gen) * 4).requires_grad_(true);
  const torch::Tensor gy = torch::randn({6, 8}, gen);
  const torch::Tensor ref = torch::sigmoid(z);
  ref.backward(gy);
  const torch::Tensor zc = z.detach().contiguous();
  torch::Tensor y = torch::empty_like(zc), gz = torch::empty_like(zc);
  const ActionSpec box{ActionKind::kBox, {5, 3}};
  ActionRows(box, zc.data_ptr<float>(), nullptr, 6, y.data_ptr<float>());
  ActionBackwardRows(box, y.data_ptr<float>(), gy.data_ptr<float>(), 6, gz.data_ptr<float>());
  EXPECT_TRUE(torch::allclose(y, ref.detach(), 1e-6, 1e-7));
  EXPECT_TRUE(torch::allclose(gz, z.grad(), 1e-5, 1e-7));
  EXPECT_TRUE(torch::allclose(DeterministicAction(zc, box), ref.detach(), 1e-6, 1e-7));
  // The categorical spec of the same parts is the per-part softmax.
  const ActionSpec cat{ActionKind::kCategorical, {5, 3}};
  ActionRows(cat, zc.data_ptr<float>(), nullptr, 6, y.data_ptr<float>());
  EXPECT_TRUE(torch::allclose(y, Softmax(zc, {5, 3}), 1e-6, 1e-7));
}

TEST(ModelsTest, BoxExplorationStaysInTheBoxAndHasTheScaleAsked) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(32);
  at::Generator gaussian = at::make_generator<at::CPUGeneratorImpl>(33);
  const NoiseSource uniform = UniformNoise(gen);
  const ActionSpec box{ActionKind::kBox, {5}};
  // Logits 0: mu = 0.5, far enough from both walls that clipping at sigma 0.05 is rare.
  const torch::Tensor z = torch::zeros({20000, 5});
  const torch::Tensor a = ExploringAction(z, box, uniform, gaussian, 0.05);
  EXPECT_GE(a.min().item<float>(), 0.0f);
  EXPECT_LE(a.max().item<float>(), 1.0f);
  EXPECT_NEAR(a.mean().item<double>(), 0.5, 0.002);
  EXPECT_NEAR(a.std().item<double>(), 0.05, 0.002);
  // Large logits push mu to the walls: the noisy actions are clipped, never outside.
  const torch::Tensor edge = ExploringAction(torch::full({1000, 5}, 30.0), box, uniform, gaussian, 0.5);
  EXPECT_LE(edge.max().item<float>(), 1.0f);
  EXPECT_GT((edge == 1.0f).sum().item<int64_t>(), 1000) << "about half the draws hit the wall";
  // Sigma 0 is the deterministic action.
  EXPECT_TRUE(torch::equal(ExploringAction(z, box, uniform, gaussian, 0.0), DeterministicAction(z, box)));
}

TEST(ModelsTest, NoiseScaleFollowsTheLinearSchedule) {
  EXPECT_DOUBLE_EQ(NoiseScaleAt(0.3, 0.1, 0, 500), 0.3);  // No decay.
  EXPECT_DOUBLE_EQ(NoiseScaleAt(0.3, 0.1, 100, 0), 0.3);
  EXPECT_NEAR(NoiseScaleAt(0.3, 0.1, 100, 50), 0.2, 1e-15);
  EXPECT_NEAR(NoiseScaleAt(0.3, 0.1, 100, 75), 0.15, 1e-15);
  EXPECT_DOUBLE_EQ(NoiseScaleAt(0.3, 0.1, 100, 100), 0.1);
  EXPECT_DOUBLE_EQ(NoiseScaleAt(0.3, 0.1, 100, 10'000), 0.1);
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
