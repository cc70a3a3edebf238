#include "actor/policy.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "models/action_head.h"
#include "models/dense.h"
#include "models/gumbel.h"
#include "models/networks.h"
#include "models/weights.h"

namespace rmarl::actor {

struct Policy::Impl {
  PolicyOptions options;
  std::vector<models::Mlp> nets;
  at::Generator generator;
  models::NoiseSource noise;
  at::Generator gaussian;  // The boxes' exploration noise.
  models::MlpTape tape;          // Reused buffers of the forward passes.
  std::vector<float> logits;
  double noise_scale = 0.1;

  models::ActionSpec Spec(size_t i) const {
    const bool box = !options.continuous.empty() && options.continuous[i];
    return {box ? models::ActionKind::kBox : models::ActionKind::kCategorical, Parts(i)};
  }

  std::vector<int64_t> Parts(size_t i) const {
    return options.action_parts.empty() ? std::vector<int64_t>{5} : options.action_parts[i];
  }
  std::vector<models::Mlp> Build() const {
    std::vector<models::Mlp> out;
    for (size_t i = 0; i < options.obs_dims.size(); ++i) {
      int64_t width = 0;
      for (int64_t p : Parts(i)) width += p;
      out.push_back(models::MakeActor(
          options.obs_dims[i], options.hidden,
          options.glorot_init ? models::Init::kGlorotUniform : models::Init::kTorchDefault, width));
    }
    return out;
  }
};

Policy::Policy(const PolicyOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  {
    // Seeded initial weights; the global generator is only touched here.
    torch::manual_seed(options.seed);
    impl_->nets = impl_->Build();
  }
  impl_->generator = at::make_generator<at::CPUGeneratorImpl>(options.seed * 7919 + 17);
  impl_->noise = models::UniformNoise(impl_->generator);
  impl_->gaussian = at::make_generator<at::CPUGeneratorImpl>(options.seed * 104729 + 31);
  impl_->noise_scale = options.noise_scale;
}

double ExplorationSigma(const v1::ExplorationConfig& x, int64_t env_steps) {
  return models::NoiseScaleAt(x.noise_scale(), x.final_noise_scale(), x.decay_env_steps(),
                              env_steps);
}

void Policy::set_noise_scale(double sigma) { impl_->noise_scale = sigma; }
double Policy::noise_scale() const { return impl_->noise_scale; }

Policy::~Policy() = default;

absl::Status Policy::Load(const v1::Weights& weights) {
  std::vector<models::Mlp> fresh = impl_->Build();
  for (size_t i = 0; i < fresh.size(); ++i) {
    if (absl::Status s = models::ImportWeights(weights.tensors(),
                                               absl::StrCat("agent", i, ".policy"), *fresh[i]);
        !s.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("weights version ", weights.version(), ": ", s.message()));
    }
  }
  impl_->nets = std::move(fresh);
  version_ = weights.version();
  return absl::OkStatus();
}

// The forward and the action heads without autograd or LibTorch's dispatch (models/dense.h,
// models/action_head.h): at the actors' batch sizes (K games) the dispatch is most of the
// cost of a LibTorch forward. Only the exploration noise is drawn through LibTorch.
void Policy::Act(const std::vector<absl::Span<const float>>& obs, int64_t k,
                 std::vector<std::vector<float>>* actions) {
  torch::InferenceMode guard;
  actions->resize(impl_->nets.size());
  for (size_t i = 0; i < impl_->nets.size(); ++i) {
    const models::MlpImpl& net = *impl_->nets[i];
    const models::ActionSpec spec = impl_->Spec(i);
    const int64_t width = spec.width();
    impl_->logits.resize(static_cast<size_t>(k * width));
    models::MlpForward(net, obs[i].data(), impl_->options.obs_dims[i], k, impl_->logits.data(),
                       &impl_->tape);
    std::vector<float>& a = (*actions)[i];
    a.resize(static_cast<size_t>(k * width));
    const bool explore = impl_->options.explore;
    if (spec.box()) {
      models::SquashRows(impl_->logits.data(), k * width, a.data());
      if (explore && impl_->noise_scale > 0) {
        const torch::Tensor n = torch::randn({k, width}, impl_->gaussian);
        const float* g = n.data_ptr<float>();
        const float sigma = static_cast<float>(impl_->noise_scale);
        for (int64_t j = 0; j < k * width; ++j) {
          a[j] = std::min(1.0f, std::max(0.0f, a[j] + sigma * g[j]));
        }
      }
    } else {
      torch::Tensor u;
      if (explore) u = impl_->noise({k, width}).contiguous();
      models::GumbelSoftmaxRows(impl_->logits.data(), explore ? u.data_ptr<float>() : nullptr, k,
                                spec.parts, a.data());
    }
  }
}

}  // namespace rmarl::actor
