// rmarl.Actor's C++ side: K Python games with PettingZoo's Parallel API as an actor::GameBatch,
// stepped by the C++ actor loop (policy from the learner's broadcast, exploration, reward
// uncertainty, chunks through the acked writer, episode reports). The Python layer
// (rmarl/actor.py) describes each agent's spaces; this file checks every value a game returns.
#include "python/src/actor_binding.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <deque>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "actor/actor.h"
#include "actor/game_batch.h"
#include "base/rng.h"
#include "base/stable_hash.h"
#include "base/status_macros.h"
#include "config/config.h"
#include "envs/reward_uncertainty.h"
#include "envs/vector_env.h"
#include "replay/checkpoint.h"
#include "replay/table.h"
#include "rmarl/v1/checkpoint.pb.h"
#include "rpc/security.h"

namespace rmarl::python {
namespace {

// One agent of a Python game as rmarl.Actor described its spaces.
struct AgentSpec {
  std::string name;
  int obs_dim = 0;
  int action_dim = 0;
  bool discrete = false;    // Discrete(n): plays an int (start + argmax), stores the one-hot.
  int64_t start = 0;        // Discrete's start.
  std::vector<float> low, high;  // Box: the env gets low + a * (high - low), a in [0, 1].
  bool unit_box = true;     // Box(0, 1): the action as it is.
};

// The noise stream Env uses for a game seeded with the same seed (envs/env.cc), so a Python
// game of rmarl's own engine draws the same model error as the C++ actor's.
constexpr uint64_t kNoiseStream = 2;

class PyGames final : public actor::GameBatch {
 public:
  using Interrupt = std::shared_ptr<std::unique_ptr<py::error_already_set>>;
  PyGames(std::vector<py::object> envs, std::vector<AgentSpec> agents, envs::ScenarioInfo info,
          const envs::RewardUncertaintyOptions& uncertainty, uint64_t seed, Interrupt interrupt)
      : interrupted_(std::move(interrupt)),
        envs_(std::move(envs)),
        agents_(std::move(agents)),
        info_(std::move(info)),
        uncertainty_(uncertainty) {
    const int n = static_cast<int>(agents_.size()), k = num_envs();
    for (const AgentSpec& a : agents_) keys_.emplace_back(a.name);
    for (const py::object& env : envs_) step_.push_back(env.attr("step"));  // Bound once.
    for (const AgentSpec& a : agents_) {
      obs_.emplace_back(static_cast<size_t>(k) * a.obs_dim);
      next_obs_.emplace_back(static_cast<size_t>(k) * a.obs_dim);
      played_.emplace_back(static_cast<size_t>(k) * a.action_dim);
    }
    rewards_.assign(static_cast<size_t>(n) * k, 0.0f);
    noisy_.assign(static_cast<size_t>(n) * k, 0.0f);
    dones_.assign(k, 0);
    time_limits_.assign(k, 0);
    for (int e = 0; e < k; ++e) {
      rng_.emplace_back(DeriveSeed(seed, static_cast<uint64_t>(e)), kNoiseStream);
      episodes_.emplace_back();
      episodes_.back().true_return.assign(n, 0.0);
      episodes_.back().noisy_return.assign(n, 0.0);
    }
    seed_ = seed;
  }

  // The first reset of every game: env k with DeriveSeed(seed, k), as VectorEnv seeds its own.
  absl::Status Start() {
    for (int e = 0; e < num_envs(); ++e) {
      py::object result;
      try {
        result = envs_[e].attr("reset")(py::arg("seed") = DeriveSeed(seed_, static_cast<uint64_t>(e)));
      } catch (py::error_already_set& err) {
        return absl::InvalidArgumentError(absl::StrCat("game ", e, ": reset raised ", err.what()));
      }
      if (absl::Status s = ReadObs(e, FirstOf(result), "reset", &obs_); !s.ok()) return s;
    }
    return absl::OkStatus();
  }

  const envs::ScenarioInfo& info() const override { return info_; }
  int num_envs() const override { return static_cast<int>(envs_.size()); }
  absl::Span<const float> obs(int agent) const override { return obs_[agent]; }
  absl::Span<const float> played(int agent) const override { return played_[agent]; }
  absl::Span<const float> next_obs(int agent) const override { return next_obs_[agent]; }
  absl::Span<const float> rewards(int agent) const override {
    return absl::MakeConstSpan(rewards_).subspan(agent * envs_.size(), envs_.size());
  }
  absl::Span<const float> noisy_rewards(int agent) const override {
    return absl::MakeConstSpan(noisy_).subspan(agent * envs_.size(), envs_.size());
  }
  absl::Span<const uint8_t> dones() const override { return dones_; }
  absl::Span<const uint8_t> time_limits() const override { return time_limits_; }
  std::vector<envs::EpisodeSummary> TakeFinishedEpisodes() override {
    std::vector<envs::EpisodeSummary> out(finished_.begin(), finished_.end());
    finished_.clear();
    return out;
  }

  absl::Status Step(absl::Span<const absl::Span<const float>> actions) override {
    if (PyErr_CheckSignals() != 0) {
      *interrupted_ = std::make_unique<py::error_already_set>();
      return absl::CancelledError("interrupted");
    }
    const int n = static_cast<int>(agents_.size()), k = num_envs();
    std::vector<double> reward(n), noisy(n);
    for (int e = 0; e < k; ++e) {
      py::dict act;
      for (int i = 0; i < n; ++i) {
        const AgentSpec& a = agents_[i];
        const float* row = actions[i].data() + static_cast<size_t>(e) * a.action_dim;
        float* played = played_[i].data() + static_cast<size_t>(e) * a.action_dim;
        if (a.discrete) {
          const int best = static_cast<int>(std::max_element(row, row + a.action_dim) - row);
          std::fill(played, played + a.action_dim, 0.0f);
          played[best] = 1.0f;
          act[keys_[i]] = py::int_(a.start + best);
        } else {
          std::copy(row, row + a.action_dim, played);
          py::array_t<float> v(a.action_dim);
          float* out = v.mutable_data();
          for (int j = 0; j < a.action_dim; ++j) {
            out[j] = a.unit_box ? row[j] : a.low[j] + row[j] * (a.high[j] - a.low[j]);
          }
          act[keys_[i]] = v;
        }
      }
      py::object result;
      try {
        result = step_[e](act);
      } catch (py::error_already_set& err) {
        return absl::InvalidArgumentError(absl::StrCat("game ", e, ": step raised ", err.what()));
      }
      if (!PyTuple_Check(result.ptr()) || PyTuple_GET_SIZE(result.ptr()) != 5) {
        return absl::InvalidArgumentError(absl::StrCat(
            "game ", e, ": step returned ", py::str(py::type::of(result)).cast<std::string>(),
            ", want the tuple (observations, rewards, terminations, truncations, infos)"));
      }
      // Borrowed items of the tuple the game returned (it holds them).
      const py::handle t0(PyTuple_GET_ITEM(result.ptr(), 0)), t1(PyTuple_GET_ITEM(result.ptr(), 1)),
          t2(PyTuple_GET_ITEM(result.ptr(), 2)), t3(PyTuple_GET_ITEM(result.ptr(), 3));
      RMARL_RETURN_IF_ERROR(ReadObs(e, t0, "step", &next_obs_));
      bool terminated = false, truncated = false;
      for (int i = 0; i < n; ++i) {
        RMARL_ASSIGN_OR_RETURN(reward[i], ReadReward(e, i, t1));
        RMARL_ASSIGN_OR_RETURN(const bool term, ReadFlag(e, i, t2, "terminations"));
        RMARL_ASSIGN_OR_RETURN(const bool trunc, ReadFlag(e, i, t3, "truncations"));
        terminated = terminated || term;
        truncated = truncated || trunc;
      }
      uncertainty_.Apply(reward.data(), noisy.data(), n, rng_[e]);
      envs::EpisodeSummary& ep = episodes_[e];
      ++ep.steps;
      for (int i = 0; i < n; ++i) {
        rewards_[i * k + e] = static_cast<float>(reward[i]);
        noisy_[i * k + e] = static_cast<float>(noisy[i]);
        ep.true_return[i] += reward[i];
        ep.noisy_return[i] += noisy[i];
      }
      dones_[e] = terminated ? 1 : 0;
      time_limits_[e] = !terminated && truncated ? 1 : 0;
      if (terminated || truncated) {
        finished_.push_back(ep);
        if (finished_.size() > envs::VectorEnv::kMaxPendingEpisodes) finished_.pop_front();
        std::fill(ep.true_return.begin(), ep.true_return.end(), 0.0);
        std::fill(ep.noisy_return.begin(), ep.noisy_return.end(), 0.0);
        ep.steps = 0;
        py::object again;
        try {
          again = envs_[e].attr("reset")();  // The next episode of the game's own streams.
        } catch (py::error_already_set& err) {
          return absl::InvalidArgumentError(absl::StrCat("game ", e, ": reset raised ", err.what()));
        }
        RMARL_RETURN_IF_ERROR(ReadObs(e, FirstOf(again), "reset", &obs_));
      } else {
        for (int i = 0; i < n; ++i) {
          const size_t w = agents_[i].obs_dim;
          std::copy_n(next_obs_[i].data() + e * w, w, obs_[i].data() + e * w);
        }
      }
    }
    return absl::OkStatus();
  }

 private:
  static py::object FirstOf(const py::object& reset_result) {
    // PettingZoo's reset returns (observations, infos); older games return observations.
    if (py::isinstance<py::tuple>(reset_result) && py::len(reset_result) == 2) {
      return reset_result.cast<py::tuple>()[0];
    }
    return reset_result;
  }

  // The value of agent i in a dict the game returned (borrowed), or null naming what is
  // missing. One hash lookup with the agent's cached key.
  absl::StatusOr<PyObject*> Entry(int e, int i, const py::handle& dict, const char* where,
                                  const char* what) {
    if (!PyDict_Check(dict.ptr())) {
      return absl::InvalidArgumentError(absl::StrCat("game ", e, ": ", where, " returned ", what,
                                                     " that are not a dict agent -> value"));
    }
    PyObject* v = PyDict_GetItemWithError(dict.ptr(), keys_[i].ptr());
    if (v == nullptr) {
      PyErr_Clear();
      return absl::InvalidArgumentError(absl::StrCat("game ", e, ": agent '", agents_[i].name,
                                                     "': ", where, " returned no ", what));
    }
    return v;
  }

  absl::Status ReadObs(int e, const py::handle& obs, const char* where,
                       std::vector<std::vector<float>>* into) {
    using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
    for (size_t i = 0; i < agents_.size(); ++i) {
      const AgentSpec& a = agents_[i];
      RMARL_ASSIGN_OR_RETURN(PyObject* item, Entry(e, static_cast<int>(i), obs, where,
                                                   "observations"));
      FloatArray v;
      if (FloatArray::check_(item)) {  // float32 and C-contiguous already: no copy.
        v = py::reinterpret_borrow<FloatArray>(item);
      } else {
        v = FloatArray::ensure(item);
      }
      if (!v || v.size() != a.obs_dim) {
        return absl::InvalidArgumentError(absl::StrCat(
            "game ", e, ": agent '", a.name, "': observation of ", v ? v.size() : 0,
            " values, want ", a.obs_dim, " (its observation_space)"));
      }
      const float* p = v.data();
      bool finite = true;
      for (int j = 0; j < a.obs_dim; ++j) finite &= std::isfinite(p[j]);
      if (!finite) {
        for (int j = 0; j < a.obs_dim; ++j) {
          if (!std::isfinite(p[j])) {
            return absl::InvalidArgumentError(absl::StrCat("game ", e, ": agent '", a.name,
                                                           "': observation[", j, "] is ", p[j]));
          }
        }
      }
      std::copy_n(p, a.obs_dim, (*into)[i].data() + static_cast<size_t>(e) * a.obs_dim);
    }
    return absl::OkStatus();
  }

  absl::StatusOr<double> ReadReward(int e, int i, const py::handle& rewards) {
    RMARL_ASSIGN_OR_RETURN(PyObject* item, Entry(e, i, rewards, "step", "reward"));
    const double r = PyFloat_AsDouble(item);
    if (r == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      return absl::InvalidArgumentError(
          absl::StrCat("game ", e, ": agent '", agents_[i].name, "': reward is not a number"));
    }
    if (!std::isfinite(r)) {
      return absl::InvalidArgumentError(
          absl::StrCat("game ", e, ": agent '", agents_[i].name, "': reward is ", r));
    }
    return r;
  }

  absl::StatusOr<bool> ReadFlag(int e, int i, const py::handle& flags, const char* field) {
    RMARL_ASSIGN_OR_RETURN(PyObject* item,
                           Entry(e, i, flags, "step", absl::StrCat(field, " entry").c_str()));
    const int v = PyObject_IsTrue(item);
    if (v < 0) {
      PyErr_Clear();
      return absl::InvalidArgumentError(absl::StrCat("game ", e, ": agent '", agents_[i].name,
                                                     "': its ", field, " entry is not a bool"));
    }
    return v == 1;
  }

  // A KeyboardInterrupt (or other signal exception) caught during a step, rethrown by run.
  Interrupt interrupted_;
  std::vector<py::object> envs_;
  std::vector<AgentSpec> agents_;
  std::vector<py::str> keys_;  // The agents' names as Python strings, made once.
  std::vector<py::object> step_;  // Each game's bound step method.
  envs::ScenarioInfo info_;
  envs::RewardUncertainty uncertainty_;
  uint64_t seed_ = 0;
  std::vector<std::vector<float>> obs_, next_obs_, played_;
  std::vector<float> rewards_, noisy_;  // [agent][env].
  std::vector<uint8_t> dones_, time_limits_;
  std::vector<Rng> rng_;
  std::vector<envs::EpisodeSummary> episodes_;
  std::deque<envs::EpisodeSummary> finished_;
};

// SIGINT and SIGTERM while the loop runs: it may be waiting for the replay server (holding
// the GIL, so Python's own handlers cannot run); the flag stops it as rmarl-actor's does.
std::atomic<bool>* g_stop = nullptr;
extern "C" void OnStopSignal(int) {
  if (g_stop != nullptr) g_stop->store(true);
}

[[noreturn]] void RaiseStatus(const absl::Status& s) {
  const std::string message(s.message());
  if (s.code() == absl::StatusCode::kInvalidArgument) throw py::value_error(message);
  throw std::runtime_error(message);
}

// rmarl.Actor.run: `agents` is rmarl/actor.py's description of the game's spaces (one dict
// per agent: name, obs_dim, action_dim, discrete, start, low, high).
py::dict RunPythonActor(const py::function& env_fn, const py::list& agents,
                        const std::string& config_text, const std::vector<std::string>& overrides,
                        const py::dict& options) {
  absl::StatusOr<v1::ExperimentConfig> config =
      ParseExperimentConfig(config_text, overrides, "rmarl.Actor config");
  if (!config.ok()) RaiseStatus(config.status());
  absl::StatusOr<envs::ScenarioInfo> want = GameInfoFor(config->env());
  if (!want.ok()) RaiseStatus(want.status());
  std::vector<AgentSpec> specs;
  envs::ScenarioInfo info = *want;
  info.agents.clear();
  for (const py::handle& h : agents) {
    const py::dict d = py::reinterpret_borrow<py::dict>(h);
    AgentSpec a;
    a.name = d["name"].cast<std::string>();
    a.obs_dim = d["obs_dim"].cast<int>();
    a.action_dim = d["action_dim"].cast<int>();
    a.discrete = d["discrete"].cast<bool>();
    a.start = d["start"].cast<int64_t>();
    if (!a.discrete) {
      a.low = d["low"].cast<std::vector<float>>();
      a.high = d["high"].cast<std::vector<float>>();
      for (int j = 0; j < a.action_dim; ++j) {
        a.unit_box = a.unit_box && a.low[j] == 0.0f && a.high[j] == 1.0f;
      }
    }
    envs::AgentInfo agent;
    agent.name = a.name;
    agent.obs_dim = a.obs_dim;
    agent.action_dim = a.action_dim;
    agent.action_parts = {{envs::ActionPart::Kind::kMove, a.action_dim, 0}};
    // Team membership is the config's (env.external), matched by name.
    for (const envs::AgentInfo& w : want->agents) {
      if (w.name == a.name) agent.adversary = w.adversary;
    }
    info.agents.push_back(agent);
    specs.push_back(std::move(a));
  }
  // The game's agents in the config's order and with its widths and spaces.
  const v1::Schema schema = *SchemaFor(*config);
  for (size_t i = 0; i < specs.size() && i < want->agents.size(); ++i) {
    if (specs[i].name != want->agents[i].name) {
      throw py::value_error(absl::StrCat("agents: the game's agent ", i, " is '", specs[i].name,
                                         "', env.external.agents[", i, "].name is '",
                                         want->agents[i].name, "'"));
    }
    const bool discrete = schema.agents(static_cast<int>(i)).action_space() == v1::DISCRETE;
    if (specs[i].discrete != discrete) {
      throw py::value_error(absl::StrCat(
          "agent '", specs[i].name, "': the game's action space is ",
          specs[i].discrete ? "Discrete" : "a Box", ", env.external.agents[", i,
          "].action_space is ", discrete ? "DISCRETE" : "CONTINUOUS"));
    }
  }
  actor::ActorOptions o;
  o.config = *config;
  o.replay_address = options.contains("replay") ? options["replay"].cast<std::string>()
                                                : config->addresses().replay();
  o.learner_address = options.contains("learner") ? options["learner"].cast<std::string>()
                                                  : config->addresses().learner();
  o.actor_id = options["actor_id"].cast<uint64_t>();
  o.num_envs = options["num_envs"].cast<int>();
  o.seed = options["seed"].cast<uint64_t>();
  o.max_env_steps = options["max_env_steps"].cast<int64_t>();
  o.first_weights_wait = absl::Seconds(options["first_weights_wait_s"].cast<double>());
  o.startup_timeout = absl::Seconds(options["startup_timeout_s"].cast<double>());
  absl::StatusOr<ClientSecurity> security = ClientSecurityFrom(config->security());
  if (!security.ok()) RaiseStatus(security.status());
  o.security = *security;
  // As rmarl-actor: a token names its holder, and the servers take this actor's writes only
  // under the id of that name; without one, 0 is the host's id.
  if (o.security.token && !o.security.token->shared()) {
    const uint64_t own = ActorIdForName(o.security.token->name);
    if (o.actor_id != 0 && o.actor_id != own) {
      throw py::value_error(absl::StrCat("actor_id: ", o.actor_id, " is not the id of this ",
                                         "actor's token '", o.security.token->name, "' (", own,
                                         "); leave it 0"));
    }
    o.actor_id = own;
  } else if (o.actor_id == 0) {
    char host[256] = {0};
    gethostname(host, sizeof(host) - 1);
    o.actor_id = StableActorId(host);
  }
  const envs::EnvOptions env_options = EnvOptionsFor(*config);
  const PyGames::Interrupt interrupted = std::make_shared<std::unique_ptr<py::error_already_set>>();
  o.make_games = [&](int k, uint64_t seed) -> absl::StatusOr<std::unique_ptr<actor::GameBatch>> {
    std::vector<py::object> envs;
    for (int e = 0; e < k; ++e) {
      try {
        envs.push_back(env_fn());
      } catch (py::error_already_set& err) {
        return absl::InvalidArgumentError(absl::StrCat("env_fn raised ", err.what()));
      }
    }
    auto made = std::make_unique<PyGames>(std::move(envs), specs, info,
                                          env_options.reward_uncertainty, seed, interrupted);
    RMARL_RETURN_IF_ERROR(made->Start());
    return std::unique_ptr<actor::GameBatch>(std::move(made));
  };
  std::atomic<bool> stop{false};
  o.stop = &stop;
  struct sigaction on_stop {}, old_int{}, old_term{};
  on_stop.sa_handler = OnStopSignal;
  sigemptyset(&on_stop.sa_mask);
  g_stop = &stop;
  sigaction(SIGINT, &on_stop, &old_int);
  sigaction(SIGTERM, &on_stop, &old_term);
  absl::StatusOr<actor::ActorResult> r = actor::RunActor(o);
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  g_stop = nullptr;
  if (*interrupted) throw **interrupted;
  if (!r.ok()) RaiseStatus(r.status());
  py::dict out;
  out["env_steps"] = r->env_steps;
  out["episodes"] = r->episodes;
  out["weight_swaps"] = r->weight_swaps;
  out["policy_version"] = r->policy_version;
  out["flushed"] = r->flushed;
  out["stopped"] = stop.load();
  out["loop_seconds"] = r->loop_seconds;  // By SIGINT or SIGTERM (after flushing).
  out["chunks_acked"] = r->writer.chunks_acked;
  out["transitions_acked"] = r->writer.transitions_acked;
  return out;
}

// A replay checkpoint file's rows, oldest first: {column name: float32 [rows, width]}, plus
// "scenario". For inspecting what actors stored (and the tests comparing two actors).
py::dict ReadReplayCheckpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  uint64_t header_len = 0;
  in.read(magic, 8);
  in.read(reinterpret_cast<char*>(&header_len), 8);
  if (!in || std::string(magic, 8) != "RMARLRC1" || header_len > (uint64_t{1} << 30)) {
    PyErr_SetString(PyExc_ValueError, (path + ": not a replay checkpoint").c_str());
    throw py::error_already_set();
  }
  std::string bytes(header_len, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(header_len));
  v1::ReplayCheckpointHeader header;
  if (!in || !header.ParseFromString(bytes)) {
    throw py::value_error(path + ": its header is corrupt");
  }
  replay::TableOptions t;
  t.schema = header.schema();
  t.capacity = header.capacity();
  absl::StatusOr<std::unique_ptr<replay::Table>> table = replay::Table::Create(t);
  if (!table.ok()) RaiseStatus(table.status());
  if (absl::Status s = replay::RestoreCheckpoint(path, table->get()); !s.ok()) RaiseStatus(s);
  const replay::TableSnapshot snap = (*table)->Snapshot();
  const std::vector<ColumnSpec>& columns = (*table)->columns();
  const int64_t rows = static_cast<int64_t>(snap.end_row - snap.first_row);
  std::vector<py::array_t<float>> arrays;
  std::vector<char*> dest;
  for (const ColumnSpec& c : columns) {
    arrays.emplace_back(std::vector<py::ssize_t>{rows, c.width});
    dest.push_back(reinterpret_cast<char*>(arrays.back().mutable_data()));
  }
  const auto [first, n] = (*table)->CopyRows(snap.first_row, snap.end_row, rows, dest);
  (void)first;
  py::dict out;
  out["scenario"] = header.schema().scenario();
  out["rows"] = n;
  for (size_t c = 0; c < columns.size(); ++c) out[py::str(columns[c].name)] = arrays[c];
  return out;
}

}  // namespace

void BindActor(py::module_& m) {
  m.def("read_replay_checkpoint", &ReadReplayCheckpoint, py::arg("path"));
  m.def("run_actor", &RunPythonActor, py::arg("env_fn"), py::arg("agents"),
        py::arg("config_text"), py::arg("overrides"), py::arg("options"));
  m.def("derive_seed", [](uint64_t base, uint64_t index) { return DeriveSeed(base, index); },
        py::arg("base"), py::arg("index"));
}

}  // namespace rmarl::python
