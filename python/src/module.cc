// rmarl._rmarl: the engine (one game, and K games stepped together), trained policies and the
// cross-play evaluation, for Python (pybind11). The package python/rmarl/__init__.py builds
// the documented API on it (parallel_env, VectorEnv, Policy, evaluate); this layer converts
// and checks arguments and turns absl::Status into Python exceptions (InvalidArgument:
// ValueError, NotFound: FileNotFoundError, anything else: RuntimeError).
#include <ATen/CPUGeneratorImpl.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <torch/torch.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/synchronization/mutex.h"
#include "config/config.h"
#include "envs/env.h"
#include "python/src/actor_binding.h"
#include "envs/scenario.h"
#include "envs/vector_env.h"
#include "models/action_head.h"
#include "models/gumbel.h"
#include "tools/eval.h"
#include "tools/run_actors.h"

namespace py = pybind11;

namespace rmarl::python {
namespace {

[[noreturn]] void Raise(const absl::Status& s) {
  const std::string message(s.message());
  switch (s.code()) {
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kOutOfRange:
    case absl::StatusCode::kDataLoss:  // A damaged file (a policy export, a checkpoint).
      throw py::value_error(message);
    case absl::StatusCode::kNotFound:
      PyErr_SetString(PyExc_FileNotFoundError, message.c_str());
      throw py::error_already_set();
    default:
      throw std::runtime_error(message);
  }
}

void Check(const absl::Status& s) {
  if (!s.ok()) Raise(s);
}

envs::EnvOptions Options(double lam, double kappa, int max_cycles, bool continuous) {
  envs::EnvOptions o;
  o.episode_limit = max_cycles;
  o.continuous_actions = continuous;
  o.reward_uncertainty.lambda = lam;
  o.reward_uncertainty.kappa = kappa;
  if (max_cycles < 1) throw py::value_error(absl::StrCat("max_cycles: ", max_cycles, " < 1"));
  if (absl::Status s = o.Validate(); !s.ok()) {
    // Name the Python keyword, not the C++ field.
    std::string m(s.message());
    if (m.find("lambda") != std::string::npos) m = absl::StrCat("lam: ", m);
    throw py::value_error(m);
  }
  return o;
}

// PettingZoo's MPE names: adversary_<k> and agent_<k>, numbered within each role.
std::vector<std::string> AgentNames(const envs::ScenarioInfo& info) {
  std::vector<std::string> names;
  if (!envs::CreateScenario(info.name).ok()) {  // An external game: its own agent ids.
    for (const envs::AgentInfo& a : info.agents) names.push_back(a.name);
    return names;
  }
  int adversaries = 0, agents = 0;
  for (const envs::AgentInfo& a : info.agents) {
    names.push_back(a.adversary ? absl::StrCat("adversary_", adversaries++)
                                : absl::StrCat("agent_", agents++));
  }
  return names;
}

py::dict InfoDict(const envs::ScenarioInfo& info) {
  py::dict d;
  d["name"] = info.name;
  d["paper_name"] = info.paper_name;
  d["agents"] = AgentNames(info);
  std::vector<int> dims;
  std::vector<bool> adversary;
  for (const envs::AgentInfo& a : info.agents) {
    dims.push_back(a.obs_dim);
    adversary.push_back(a.adversary);
  }
  d["obs_dims"] = dims;
  std::vector<int> action_dims;
  std::vector<std::vector<int>> parts;
  for (const envs::AgentInfo& a : info.agents) {
    action_dims.push_back(a.action_dim);
    parts.emplace_back();
    for (const envs::ActionPart& p : a.action_parts) parts.back().push_back(p.dim);
  }
  d["action_dims"] = action_dims;
  d["action_parts"] = parts;
  d["dim_c"] = info.dim_c;
  d["adversary"] = adversary;
  d["metric_names"] = info.metric_names;
  d["shared_reward"] = info.shared_reward;
  return d;
}

py::dict EpisodeDict(const envs::ScenarioInfo& info, const envs::EpisodeSummary& e) {
  py::dict d;
  d["steps"] = e.steps;
  d["true_return"] = e.true_return;
  d["noisy_return"] = e.noisy_return;
  py::dict metrics;
  for (size_t m = 0; m < e.metrics.size(); ++m) metrics[py::str(info.metric_names[m])] = e.metrics[m];
  d["metrics"] = metrics;
  return d;
}

// `what` must be a float32 (or, if allowed, float64) ndarray of exactly `shape`.
void CheckArray(const py::array& a, const std::vector<py::ssize_t>& shape, bool allow_f64,
                const std::string& what) {
  const py::dtype dt = a.dtype();
  const bool f32 = dt.kind() == 'f' && dt.itemsize() == 4;
  const bool f64 = dt.kind() == 'f' && dt.itemsize() == 8;
  if (!f32 && !(allow_f64 && f64)) {
    throw py::type_error(absl::StrCat(what, ": dtype ", py::cast<std::string>(py::str(static_cast<const py::handle&>(dt))), ", want float32",
                                      allow_f64 ? " or float64" : ""));
  }
  std::vector<std::string> got, want;
  for (py::ssize_t i = 0; i < a.ndim(); ++i) got.push_back(absl::StrCat(a.shape(i)));
  for (py::ssize_t d : shape) want.push_back(absl::StrCat(d));
  if (got != want) {
    throw py::value_error(absl::StrCat(what, ": shape (", absl::StrJoin(got, ", "), "), want (",
                                       absl::StrJoin(want, ", "), ")"));
  }
}

envs::Vec2 ReadVec2(const py::handle& h, const std::string& field) {
  const std::vector<double> v = py::cast<std::vector<double>>(h);
  if (v.size() != 2) throw py::value_error(absl::StrCat(field, ": want 2 values, got ", v.size()));
  return envs::Vec2(v[0], v[1]);
}

// {"goal": int (optional), "agents": [{"p_pos", "p_vel", "c", "color", "goal_a", "goal_b",
// "key"}], "landmarks": [...]}: the golden files' state layout.
envs::WorldState ReadState(const py::dict& state) {
  envs::WorldState w;
  if (state.contains("goal") && !state["goal"].is_none()) w.goal = py::cast<int>(state["goal"]);
  for (const char* group : {"agents", "landmarks"}) {
    if (!state.contains(group)) throw py::value_error(absl::StrCat("state: no '", group, "'"));
    int k = 0;
    for (const py::handle& e : py::cast<py::list>(state[group])) {
      const std::string at = absl::StrCat("state.", group, "[", k++, "]");
      const py::dict d = py::cast<py::dict>(e);
      envs::EntityState s;
      s.pos = ReadVec2(d["p_pos"], at + ".p_pos");
      s.vel = ReadVec2(d["p_vel"], at + ".p_vel");
      if (d.contains("c") && !d["c"].is_none()) {
        s.comm = py::cast<std::vector<double>>(d["c"]);  // Env::LoadState checks its length.
      }
      if (d.contains("color") && !d["color"].is_none()) {
        const std::vector<double> c = py::cast<std::vector<double>>(d["color"]);
        if (c.size() != 3 && c.size() != 4) {
          throw py::value_error(absl::StrCat(at, ".color: want 3 or 4 values, got ", c.size()));
        }
        std::copy(c.begin(), c.end(), s.color.begin());
      }
      if (std::string(group) == "agents") {
        // The golden files' private state: goals as {"kind": "agent"|"landmark", "index"}
        // (resolved to entity indices once the agent count is known, below) and a key.
        for (const char* key : {"goal_a", "goal_b"}) {
          if (!d.contains(key) || d[key].is_none()) continue;
          const py::dict g = py::cast<py::dict>(d[key]);
          const std::string kind = py::cast<std::string>(g["kind"]);
          if (kind != "agent" && kind != "landmark") {
            throw py::value_error(absl::StrCat(at, ".", key, ".kind: want 'agent' or 'landmark', got '", kind, "'"));
          }
          const int index = py::cast<int>(g["index"]);
          // Landmarks are encoded below zero until the agent count is known.
          (std::string(key) == "goal_a" ? s.priv.goal_a : s.priv.goal_b) =
              kind == "agent" ? index : -2 - index;
        }
        if (d.contains("key") && !d["key"].is_none()) s.priv.key = py::cast<std::vector<double>>(d["key"]);
      }
      (std::string(group) == "agents" ? w.agents : w.landmarks).push_back(s);
    }
  }
  const int n = static_cast<int>(w.agents.size());
  for (envs::EntityState& a : w.agents) {
    for (int* g : {&a.priv.goal_a, &a.priv.goal_b}) {
      if (*g <= -2) *g = n + (-2 - *g);  // Landmark k -> entity n + k.
    }
  }
  return w;
}

// One game (rmarl.parallel_env builds on it).
class Env {
 public:
  Env(const std::string& scenario, double lam, double kappa, int max_cycles, bool continuous) {
    absl::StatusOr<std::unique_ptr<envs::Env>> e =
        envs::Env::Create(scenario, Options(lam, kappa, max_cycles, continuous));
    Check(e.status());
    env_ = *std::move(e);
  }
  py::dict info() const { return InfoDict(env_->info()); }
  void reset(uint64_t seed) { env_->Reset(seed); }
  void reset_next() { env_->Reset(); }  // The next episode from the current random streams.
  void load_state(const py::dict& state) { Check(env_->LoadState(ReadState(state))); }
  // actions: every agent's action vector concatenated (joint_action_dim values), or
  // [num_agents, action_dim] where every agent has the same action_dim; float32 (decoded in
  // float, as MADDPG's actions) or float64.
  void step(const py::array& actions) {
    const envs::ScenarioInfo& info = env_->info();
    const int n = env_->num_agents();
    if (actions.ndim() == 2 && info.max_action_dim() * n == info.joint_action_dim()) {
      CheckArray(actions, {n, info.max_action_dim()}, /*allow_f64=*/true, "actions");
    } else {
      CheckArray(actions, {info.joint_action_dim()}, /*allow_f64=*/true, "actions");
    }
    if (actions.dtype().itemsize() == 4) {
      auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(actions);
      Check(env_->Step(absl::MakeConstSpan(a.data(), static_cast<size_t>(a.size()))));
    } else {
      auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(actions);
      Check(env_->Step(absl::MakeConstSpan(a.data(), static_cast<size_t>(a.size()))));
    }
  }
  py::array observe(int agent, bool f64) const {
    CheckAgent(agent);
    const int dim = env_->info().agents[agent].obs_dim;
    if (f64) {
      py::array_t<double> out(dim);
      env_->Observe(agent, out.mutable_data());
      return std::move(out);
    }
    py::array_t<float> out(dim);
    env_->Observe(agent, out.mutable_data());
    return std::move(out);
  }
  std::vector<double> rewards() const { return Vec(env_->rewards()); }
  std::vector<double> noisy_rewards() const { return Vec(env_->noisy_rewards()); }
  std::vector<double> individual_rewards() const { return Vec(env_->individual_rewards()); }
  py::dict episode() const { return EpisodeDict(env_->info(), env_->episode()); }
  int steps() const { return env_->steps(); }
  bool time_limit_reached() const { return env_->time_limit_reached(); }

 private:
  static std::vector<double> Vec(absl::Span<const double> s) { return {s.begin(), s.end()}; }
  void CheckAgent(int agent) const {
    if (agent < 0 || agent >= env_->num_agents()) {
      throw py::index_error(absl::StrCat("agent index ", agent, " out of range [0, ",
                                         env_->num_agents(), ")"));
    }
  }
  std::unique_ptr<envs::Env> env_;
};

// K games stepped together; its buffers are exposed as numpy views (no copy). The views keep
// this object alive (their base), so they stay valid after close() and after the Python
// VectorEnv is dropped; close() only refuses further steps.
//
// The engine is not thread-safe, and the GIL is released while it runs, so two Python threads
// could otherwise be inside it at once: every call that uses it (reset, step, take_episodes)
// holds mu_. Each takes mu_ only after releasing the GIL, and nothing holding mu_ needs the
// GIL, so a thread waiting for mu_ never blocks the one holding it. (The views only read the
// buffers' addresses, which do not change.)
class VectorEnv {
 public:
  VectorEnv(const std::string& scenario, int num_envs, double lam, double kappa, int max_cycles,
            uint64_t seed, bool continuous) {
    if (num_envs < 1) throw py::value_error(absl::StrCat("num_envs: ", num_envs, " < 1"));
    absl::StatusOr<std::unique_ptr<envs::VectorEnv>> v =
        envs::VectorEnv::Create(scenario, num_envs, seed,
                                Options(lam, kappa, max_cycles, continuous));
    Check(v.status());
    vec_ = *std::move(v);
    absl::MutexLock lock(&mu_);
    for (const envs::AgentInfo& a : vec_->info().agents) {
      actions_.emplace_back(static_cast<size_t>(num_envs) * a.action_dim);
    }
  }
  const envs::VectorEnv& vec() const { return *vec_; }
  bool closed() const { return closed_; }
  void close() { closed_ = true; }
  void reset(uint64_t seed) {
    CheckOpen();
    py::gil_scoped_release release;
    absl::MutexLock lock(&mu_);
    vec_->Reset(seed);
  }
  // actions: float32 [num_envs, joint_action_dim] (each env's agents' action vectors
  // concatenated), or [num_envs, num_agents, action_dim] where every agent has the same
  // action_dim; the GIL is released while stepping.
  void step(const py::array& actions) {
    CheckOpen();
    const envs::ScenarioInfo& info = vec_->info();
    const int k = vec_->num_envs(), n = vec_->num_agents();
    if (actions.ndim() == 3 && info.max_action_dim() * n == info.joint_action_dim()) {
      CheckArray(actions, {k, n, info.max_action_dim()}, /*allow_f64=*/false, "actions");
    } else {
      CheckArray(actions, {k, info.joint_action_dim()}, /*allow_f64=*/false, "actions");
    }
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(actions);
    const float* src = a.data();
    absl::Status s;
    {
      py::gil_scoped_release release;
      absl::MutexLock lock(&mu_);
      // [env][joint] -> per agent [env][action_dim_i], the engine's layout.
      for (int e = 0; e < k; ++e) {
        for (int i = 0; i < n; ++i) {
          const size_t dim = info.agents[i].action_dim;
          std::memcpy(&actions_[i][static_cast<size_t>(e) * dim], src, dim * sizeof(float));
          src += dim;
        }
      }
      std::vector<absl::Span<const float>> spans(actions_.begin(), actions_.end());
      s = vec_->Step(spans);
    }
    Check(s);
  }
  py::list take_episodes() {
    std::vector<envs::EpisodeSummary> finished;
    {
      py::gil_scoped_release release;
      absl::MutexLock lock(&mu_);
      finished = vec_->TakeFinishedEpisodes();
    }
    py::list out;
    for (const envs::EpisodeSummary& e : finished) out.append(EpisodeDict(vec_->info(), e));
    return out;
  }

 private:
  void CheckOpen() const {
    if (closed_) throw std::runtime_error("VectorEnv is closed");
  }
  std::unique_ptr<envs::VectorEnv> vec_;  // Set once; the engine's calls under mu_.
  absl::Mutex mu_;
  std::vector<std::vector<float>> actions_ ABSL_GUARDED_BY(mu_);
  bool closed_ = false;  // Read and written with the GIL held.
};

// A read-only view of `n` floats (or bytes) at `data`, shaped `shape` with `strides`, owned by
// `base` (the VectorEnv's Python object).
template <typename T>
py::array View(const T* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides,
               const py::object& base) {
  py::array a(py::dtype::of<T>(), std::move(shape), std::move(strides), data, base);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::tuple AgentViews(const py::object& self, bool next) {
  const VectorEnv& v = self.cast<const VectorEnv&>();
  const envs::VectorEnv& vec = v.vec();
  const py::ssize_t k = vec.num_envs();
  py::list out;
  for (int i = 0; i < vec.num_agents(); ++i) {
    const py::ssize_t d = vec.info().agents[i].obs_dim;
    const float* p = (next ? vec.next_obs(i) : vec.obs(i)).data();
    out.append(View(p, {k, d}, {static_cast<py::ssize_t>(d * sizeof(float)), sizeof(float)}, self));
  }
  return py::tuple(out);
}

// [num_envs, num_agents] over the engine's [agent][env] block.
py::array RewardView(const py::object& self, bool noisy) {
  const envs::VectorEnv& vec = self.cast<const VectorEnv&>().vec();
  const py::ssize_t k = vec.num_envs(), n = vec.num_agents();
  const float* p = (noisy ? vec.all_noisy_rewards() : vec.all_rewards()).data();
  return View(p, {k, n}, {sizeof(float), static_cast<py::ssize_t>(k * sizeof(float))}, self);
}

py::array FlagView(const py::object& self, bool time_limits) {
  const envs::VectorEnv& vec = self.cast<const VectorEnv&>().vec();
  const uint8_t* p = (time_limits ? vec.time_limits() : vec.dones()).data();
  return View(p, {static_cast<py::ssize_t>(vec.num_envs())}, {1}, self);
}

// The actor networks of a training run, for batched inference (softmax of the logits when
// deterministic, as rmarlctl eval plays; else a Gumbel-softmax sample, as actors explore).
class Policy {
 public:
  explicit Policy(const std::string& run_dir, uint64_t seed)
      : generator_(at::make_generator<at::CPUGeneratorImpl>(seed)),
        gaussian_(at::make_generator<at::CPUGeneratorImpl>(seed * 104729 + 5)) {
    absl::StatusOr<tools::RunActors> r = tools::LoadRunActors(run_dir);
    Check(r.status());
    run_ = *std::move(r);
    absl::StatusOr<envs::ScenarioInfo> info = GameInfoFor(run_.config.env());
    Check(info.status());
    info_ = *std::move(info);
    absl::StatusOr<v1::Schema> schema = SchemaFor(run_.config);
    Check(schema.status());
    schema_ = *std::move(schema);
  }
  py::dict info() const {
    py::dict d = InfoDict(info_);
    std::vector<std::string> spaces;
    for (const v1::AgentSchema& a : schema_.agents()) {
      spaces.push_back(v1::ActionSpace_Name(a.action_space()));
    }
    d["action_spaces"] = spaces;
    // One kind for the whole run, or "MIXED" (external games state each agent's).
    bool same = true;
    for (const std::string& k : spaces) same = same && k == spaces.front();
    d["action_space"] = same && !spaces.empty() ? spaces.front() : std::string("MIXED");
    return d;
  }
  double lam() const { return run_.config.env().reward_uncertainty().lambda(); }
  std::string algorithm(bool adversary) const {
    return v1::Algorithm_Name(adversary ? run_.config.algorithm().adversaries()
                                        : run_.config.algorithm().agents());
  }
  // observations: one float32 [K, obs_dim_i] array per agent -> one float32 [K, action_dim_i]
  // per agent (one softmax per action part).
  py::list act(const py::list& observations, bool deterministic) {
    const envs::ScenarioInfo& info = info_;
    const int n = info.num_agents();
    if (static_cast<int>(observations.size()) != n) {
      throw py::value_error(absl::StrCat("observations: ", observations.size(),
                                         " arrays, want one per agent (", n, ")"));
    }
    std::vector<py::array_t<float, py::array::c_style | py::array::forcecast>> obs;
    py::ssize_t k = -1;
    for (int i = 0; i < n; ++i) {
      const py::array a = py::cast<py::array>(observations[i]);
      const std::string what = absl::StrCat("observations[", i, "] (", AgentNames(info)[i], ")");
      if (a.ndim() != 2) throw py::value_error(absl::StrCat(what, ": want a [K, ", info.agents[i].obs_dim, "] array"));
      if (k < 0) k = a.shape(0);
      CheckArray(a, {k, info.agents[i].obs_dim}, /*allow_f64=*/false, what);
      obs.push_back(py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a));
    }
    py::list out;
    torch::InferenceMode guard;
    const models::NoiseSource noise = models::UniformNoise(generator_);
    for (int i = 0; i < n; ++i) {
      const torch::Tensor x =
          torch::from_blob(const_cast<float*>(obs[i].data()), {k, info.agents[i].obs_dim});
      const torch::Tensor logits = run_.actors[i]->forward(x);
      const torch::Tensor a =
          (deterministic ? models::DeterministicAction(logits, Spec(i))
                         : models::ExploringAction(logits, Spec(i), noise, gaussian_, Sigma()))
              .contiguous();
      py::array_t<float> result({k, static_cast<py::ssize_t>(a.size(1))});
      std::memcpy(result.mutable_data(), a.data_ptr<float>(), a.numel() * sizeof(float));
      out.append(result);
    }
    return out;
  }

 private:
  models::ActionSpec Spec(int i) const {
    const bool box = schema_.agents(i).action_space() == v1::CONTINUOUS;
    return {box ? models::ActionKind::kBox : models::ActionKind::kCategorical,
            info_.agents[i].part_dims()};
  }
  // The exploration sigma the run's actors ended on (continuous runs).
  double Sigma() const {
    const v1::ExplorationConfig& x = run_.config.algorithm().exploration();
    return x.decay_env_steps() > 0 ? x.final_noise_scale() : x.noise_scale();
  }

  tools::RunActors run_;
  envs::ScenarioInfo info_;
  v1::Schema schema_;
  at::Generator generator_, gaussian_;
};

py::dict Evaluate(const std::string& agents_run, const std::string& adversaries_run, double lam,
                  int64_t episodes, uint64_t seed, bool sample) {
  tools::EvalOptions o;
  o.agents_run = agents_run;
  o.adversaries_run = adversaries_run;
  o.lambda = lam;
  o.episodes = episodes;
  o.seed = seed;
  o.sample = sample;
  absl::StatusOr<tools::EvalResult> r;
  {
    py::gil_scoped_release release;
    r = tools::Evaluate(o);
  }
  Check(r.status());
  py::dict d;
  d["scenario"] = r->scenario;
  d["episodes"] = r->episodes;
  d["lambda"] = r->lambda;
  py::dict metrics;
  for (const tools::MetricStat& m : r->metrics) {
    py::dict s;
    s["mean"] = m.mean;
    s["ci95"] = m.ci95;
    s["stddev"] = m.stddev;
    metrics[py::str(m.name)] = s;
  }
  d["metrics"] = metrics;
  return d;
}

}  // namespace
}  // namespace rmarl::python

PYBIND11_MODULE(_rmarl, m) {
  using namespace rmarl::python;
  m.doc() = "rmarl's C++ engine, policies and evaluation (use the rmarl package's API)";
  BindActor(m);
  m.def("scenarios", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const std::string& name : rmarl::envs::RegisteredScenarios()) {
      auto s = rmarl::envs::CreateScenario(name);
      out.emplace_back(name, (*s)->info().paper_name);
    }
    return out;
  });
  py::class_<Env>(m, "Env")
      .def(py::init<const std::string&, double, double, int, bool>(), py::arg("scenario"),
           py::arg("lam"), py::arg("kappa"), py::arg("max_cycles"),
           py::arg("continuous") = false)
      .def("info", &Env::info)
      .def("reset", &Env::reset, py::arg("seed"))
      .def("reset_next", &Env::reset_next)
      .def("load_state", &Env::load_state, py::arg("state"))
      .def("step", &Env::step, py::arg("actions"))
      .def("observe", &Env::observe, py::arg("agent"), py::arg("f64") = false)
      .def("rewards", &Env::rewards)
      .def("noisy_rewards", &Env::noisy_rewards)
      .def("individual_rewards", &Env::individual_rewards)
      .def("episode", &Env::episode)
      .def("steps", &Env::steps)
      .def("time_limit_reached", &Env::time_limit_reached);
  py::class_<VectorEnv>(m, "VectorEnv")
      .def(py::init<const std::string&, int, double, double, int, uint64_t, bool>(),
           py::arg("scenario"), py::arg("num_envs"), py::arg("lam"), py::arg("kappa"),
           py::arg("max_cycles"), py::arg("seed"), py::arg("continuous") = false)
      .def("info", [](const VectorEnv& v) { return InfoDict(v.vec().info()); })
      .def_property_readonly("num_envs", [](const VectorEnv& v) { return v.vec().num_envs(); })
      .def_property_readonly("closed", &VectorEnv::closed)
      .def("close", &VectorEnv::close)
      .def("reset", &VectorEnv::reset, py::arg("seed"))
      .def("step", &VectorEnv::step, py::arg("actions"))
      .def("take_episodes", &VectorEnv::take_episodes)
      .def("observations", [](const py::object& self) { return AgentViews(self, false); })
      .def("next_observations", [](const py::object& self) { return AgentViews(self, true); })
      .def("rewards", [](const py::object& self) { return RewardView(self, true); })
      .def("true_rewards", [](const py::object& self) { return RewardView(self, false); })
      .def("dones", [](const py::object& self) { return FlagView(self, false); })
      .def("time_limits", [](const py::object& self) { return FlagView(self, true); });
  py::class_<Policy>(m, "Policy")
      .def(py::init<const std::string&, uint64_t>(), py::arg("run_dir"), py::arg("seed") = 1)
      .def("info", &Policy::info)
      .def("lam", &Policy::lam)
      .def("algorithm", &Policy::algorithm, py::arg("adversary"))
      .def("act", &Policy::act, py::arg("observations"), py::arg("deterministic") = true);
  m.def("evaluate", &Evaluate, py::arg("agents_run"), py::arg("adversaries_run"), py::arg("lam"),
        py::arg("episodes"), py::arg("seed"), py::arg("sample") = false);
}
