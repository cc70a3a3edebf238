// learner_bench: milliseconds per full update round (every agent: critic step, actor step,
// nature step, target updates) at batch 1024, and policy inference microseconds per env step
// (one batched forward per agent) for K = 1 and K = 64 envs. LibTorch intra-op threads 1 and 2;
// then agent-parallel rounds (learner.parallel_agents: Jacobi order, one intra-op thread per
// agent thread) on pools of 1, 2 and N (= agents) threads, and the ratio of the 2-thread
// parallel round to the 1-thread sequential one.
// "update" uses pre-built batches; "full round" also draws each agent's batch from an
// in-process replay Table holding --fill transitions (what the PyTorch peer's "full round"
// includes). Median of --reps blocks of --rounds rounds each. Table on stderr, JSON on stdout.
//
// usage: learner_bench [--rounds=50] [--reps=5] [--batch=1024] [--fill=25600] [--json_out=FILE]
//                      [--scenario=simple_spread|simple_tag] [--algorithm=maddpg|m3ddpg|rmaddpg]
//                      [--sections=seq1,seq2,parallel,continuous]
// --scenario / --algorithm run that one only; --sections picks the sequential rounds at 1 and 2
// LibTorch threads (with the inference rows), the agent-parallel rounds (default: those three)
// and `continuous`, CONTINUOUS-action rounds beside DISCRETE ones (1 thread, interleaved),
// e.g. `--scenario=simple_spread --algorithm=maddpg --sections=seq1` for the PyTorch ratio.
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "base/malloc_tuning.h"
#include "models/gumbel.h"
#include "envs/scenario.h"
#include "learner/multi_agent_ddpg.h"
#include "replay/table.h"

namespace rmarl::bench {
namespace {

struct Flags {
  int64_t rounds = 50, reps = 5, batch = 1024, fill = 25'600;
  std::string json_out, scenario, algorithm, sections = "seq1,seq2,parallel";
};

constexpr char kUsage[] =
    "learner_bench [--rounds=50] [--reps=5] [--batch=1024] [--fill=25600] [--json_out=FILE] "
    "[--scenario=simple_spread|simple_tag] [--algorithm=maddpg|m3ddpg|rmaddpg] "
    "[--sections=seq1,seq2,parallel,continuous]";

double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

learner::Batch RandomBatch(at::Generator& gen, const std::vector<int64_t>& dims, int64_t n) {
  learner::Batch b;
  for (int64_t d : dims) {
    b.agents.push_back({torch::randn({n, d}, gen), torch::softmax(torch::randn({n, 5}, gen), -1),
                        torch::randn({n}, gen), torch::randn({n, d}, gen)});
  }
  b.done = torch::zeros({n});
  return b;
}

// A replay table of the scenario's schema holding `fill` random transitions.
std::unique_ptr<replay::Table> FilledTable(const std::string& scenario, int64_t fill) {
  replay::TableOptions t;
  t.schema = SchemaOf((*envs::CreateScenario(scenario))->info());
  t.capacity = std::max<int64_t>(fill, 1);
  t.rate_limiter.min_size_to_sample = 1;
  t.rate_limiter.error_buffer = 1e18;  // No limiting: the bench draws as fast as it can.
  auto table = *replay::Table::Create(t);
  std::vector<ColumnSpec> cols = ColumnsOf(t.schema);
  constexpr int64_t kChunk = 1024;
  std::vector<std::vector<float>> data(cols.size());
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(3);
  for (uint64_t seq = 0; static_cast<int64_t>(seq) * kChunk < fill; ++seq) {
    ColumnsView view;
    view.rows = std::min<int64_t>(kChunk, fill - static_cast<int64_t>(seq) * kChunk);
    for (size_t c = 0; c < cols.size(); ++c) {
      const torch::Tensor v = torch::rand({view.rows * cols[c].width}, gen);
      data[c].assign(v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
      view.columns.push_back(reinterpret_cast<const char*>(data[c].data()));
    }
    (void)table->Insert({1, 1, seq}, false, view, absl::InfiniteFuture());
  }
  return table;
}

// ms per update round, one batch per agent (as openai/maddpg samples). With a table, each
// round first draws every agent's batch from it.
// pool > 0: agent-parallel rounds on that many threads.
// continuous: every agent's action a CONTINUOUS box (squash instead of Gumbel-softmax).
double UpdateMs(const std::vector<int64_t>& dims, const std::vector<bool>& adversary,
                learner::Rule rule, const Flags& f, replay::Table* table, int pool = 0,
                bool continuous = false) {
  learner::DdpgOptions o;
  o.obs_dims = dims;
  if (continuous) o.continuous.assign(dims.size(), true);
  o.adversary = adversary;
  o.rules.assign(dims.size(), rule);
  o.nature_rho = 2.0;
  o.parallel_agents = pool > 0;
  o.threads = pool;
  auto algo = *learner::MultiAgentDdpg::Create(o);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  std::vector<learner::Batch> batches;
  for (size_t i = 0; i < dims.size(); ++i) batches.push_back(RandomBatch(gen, dims, f.batch));
  std::vector<std::vector<std::vector<float>>> buffers(dims.size());
  auto draw = [&] {
    if (table == nullptr) return;
    for (size_t i = 0; i < dims.size(); ++i) {
      std::vector<char*> dest;
      std::vector<float*> columns;
      buffers[i].resize(table->columns().size());
      for (size_t c = 0; c < buffers[i].size(); ++c) {
        buffers[i][c].resize(f.batch * table->columns()[c].width);
        dest.push_back(reinterpret_cast<char*>(buffers[i][c].data()));
        columns.push_back(buffers[i][c].data());
      }
      (void)table->Sample(f.batch, absl::InfiniteFuture(), dest);
      batches[i] = learner::BatchFromColumns(table->columns(), f.batch, columns);
    }
  };
  for (int w = 0; w < 5; ++w) {
    draw();
    algo->Update(batches);
  }
  std::vector<double> blocks;
  for (int64_t r = 0; r < f.reps; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (int64_t k = 0; k < f.rounds; ++k) {
      draw();
      algo->Update(batches);
    }
    blocks.push_back(1e3 * Since(start) / f.rounds);
  }
  return Median(blocks);
}

// µs per env step of policy inference: one forward + Gumbel sample per agent for K envs.
double InferenceUs(const std::vector<int64_t>& dims, int64_t k, const Flags& f) {
  std::vector<models::Mlp> actors;
  for (int64_t d : dims) actors.push_back(models::MakeActor(d, 64, models::Init::kGlorotUniform));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  const models::NoiseSource noise = models::UniformNoise(gen);
  std::vector<torch::Tensor> obs;
  for (int64_t d : dims) obs.push_back(torch::randn({k, d}, gen));
  torch::InferenceMode guard;
  const int64_t steps = std::max<int64_t>(200, 20000 / k);
  std::vector<double> blocks;
  float sink = 0;
  for (int64_t r = 0; r < f.reps; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (int64_t s = 0; s < steps; ++s) {
      for (size_t i = 0; i < actors.size(); ++i) {
        sink += models::GumbelSoftmax(actors[i]->forward(obs[i]), noise).data_ptr<float>()[0];
      }
    }
    blocks.push_back(1e6 * Since(start) / steps);
  }
  if (sink == 12345.f) std::puts("");
  return Median(blocks);
}

// Keeps the entries whose name is `want` (all of them when it is empty); false if none is left.
template <typename T, typename NameOf>
bool KeepNamed(std::vector<T>& list, const std::string& want, NameOf name_of) {
  if (want.empty()) return true;
  list.erase(std::remove_if(list.begin(), list.end(),
                            [&](const T& e) { return name_of(e) != want; }),
             list.end());
  return !list.empty();
}

int Main(int argc, char** argv) {
  TuneMallocForTensors();
  Flags f;
  if (!ParseFlags(argc, argv,
                  {{"--rounds", &f.rounds},
                   {"--reps", &f.reps},
                   {"--batch", &f.batch},
                   {"--fill", &f.fill}},
                  {{"--json_out", &f.json_out},
                   {"--scenario", &f.scenario},
                   {"--algorithm", &f.algorithm},
                   {"--sections", &f.sections}},
                  kUsage)) {
    return 2;
  }
  struct Scenario {
    std::string name;
    std::vector<int64_t> dims;
    std::vector<bool> adversary;
  };
  std::vector<Scenario> scenarios = {
      {"simple_spread", {18, 18, 18}, {false, false, false}},
      {"simple_tag", {16, 16, 16, 14}, {true, true, true, false}}};
  std::vector<std::pair<std::string, learner::Rule>> rules = {
      {"maddpg", learner::Rule::kMaddpg},
      {"m3ddpg", learner::Rule::kM3ddpg},
      {"rmaddpg", learner::Rule::kRmaddpg}};
  if (!KeepNamed(scenarios, f.scenario, [](const Scenario& sc) { return sc.name; })) {
    std::fprintf(stderr, "--scenario: unknown '%s'\nusage: %s\n", f.scenario.c_str(), kUsage);
    return 2;
  }
  if (!KeepNamed(rules, f.algorithm, [](const auto& r) { return r.first; })) {
    std::fprintf(stderr, "--algorithm: unknown '%s'\nusage: %s\n", f.algorithm.c_str(), kUsage);
    return 2;
  }
  std::vector<int> sequential_threads;
  bool parallel = false, continuous = false;
  for (absl::string_view section : absl::StrSplit(f.sections, ',')) {
    if (section == "seq1") {
      sequential_threads.push_back(1);
    } else if (section == "seq2") {
      sequential_threads.push_back(2);
    } else if (section == "parallel") {
      parallel = true;
    } else if (section == "continuous") {
      continuous = true;
    } else {
      std::fprintf(stderr, "--sections: unknown section '%s' (seq1, seq2, parallel, continuous)\nusage: %s\n",
                   std::string(section).c_str(), kUsage);
      return 2;
    }
  }
  std::string json =
      absl::StrFormat("{\"benchmark\":\"learner_bench\",\"batch\":%d,\"results\":[", f.batch);
  bool first = true;
  auto sep = [&first] { return std::exchange(first, false) ? "" : ","; };
  for (int threads : sequential_threads) {
    at::set_num_threads(threads);
    for (const Scenario& sc : scenarios) {
      std::unique_ptr<replay::Table> table = FilledTable(sc.name, f.fill);
      for (const auto& [algo, rule] : rules) {
        const double ms = UpdateMs(sc.dims, sc.adversary, rule, f, nullptr);
        const double full_ms = UpdateMs(sc.dims, sc.adversary, rule, f, table.get());
        std::fprintf(stderr, "%-14s threads %d  %-8s update %7.2f ms/round  full round %7.2f\n",
                     sc.name.c_str(), threads, algo.c_str(), ms, full_ms);
        absl::StrAppendFormat(&json,
                              "%s{\"scenario\":\"%s\",\"threads\":%d,\"algorithm\":\"%s\","
                              "\"update_ms\":%.3f,\"full_round_ms\":%.3f,\"fill\":%d}",
                              sep(), sc.name, threads, algo, ms, full_ms, f.fill);
      }
      for (int64_t k : {1, 64}) {
        const double us = InferenceUs(sc.dims, k, f);
        std::fprintf(stderr, "%-14s threads %d  inference K=%-3lld %8.1f us/step\n",
                     sc.name.c_str(), threads, static_cast<long long>(k), us);
        absl::StrAppendFormat(&json,
                              "%s{\"scenario\":\"%s\",\"threads\":%d,\"inference_envs\":%d,"
                              "\"inference_us_per_step\":%.2f}",
                              sep(), sc.name, threads, k, us);
      }
    }
  }
  // Agent-parallel rounds: one intra-op thread everywhere, the pool is the parallelism.
  at::set_num_threads(1);
  for (const Scenario& sc : parallel ? scenarios : std::vector<Scenario>{}) {
    std::unique_ptr<replay::Table> table = FilledTable(sc.name, f.fill);
    const int n = static_cast<int>(sc.dims.size());
    for (const auto& [algo, rule] : rules) {
      const double sequential = UpdateMs(sc.dims, sc.adversary, rule, f, nullptr);
      for (int pool : {1, 2, n}) {
        const double ms = UpdateMs(sc.dims, sc.adversary, rule, f, nullptr, pool);
        const double full_ms = UpdateMs(sc.dims, sc.adversary, rule, f, table.get(), pool);
        std::fprintf(stderr,
                     "%-14s parallel %d  %-8s update %7.2f ms/round  full round %7.2f  "
                     "(%.2fx the sequential 1-thread round, %.2f ms)\n",
                     sc.name.c_str(), pool, algo.c_str(), ms, full_ms, ms / sequential, sequential);
        absl::StrAppendFormat(&json,
                              "%s{\"scenario\":\"%s\",\"parallel_agents\":true,\"pool_threads\":%d,"
                              "\"algorithm\":\"%s\",\"update_ms\":%.3f,\"full_round_ms\":%.3f,"
                              "\"sequential_update_ms\":%.3f,\"ratio_to_sequential\":%.3f,"
                              "\"fill\":%d}",
                              sep(), sc.name, pool, algo, ms, full_ms, sequential, ms / sequential,
                              f.fill);
      }
    }
  }
  // CONTINUOUS against DISCRETE rounds (1 thread, no table), side by side: the two
  // alternate three times and each keeps the median of its medians.
  at::set_num_threads(1);
  for (const Scenario& sc : continuous ? scenarios : std::vector<Scenario>{}) {
    for (const auto& [algo, rule] : rules) {
      std::vector<double> discrete_ms, continuous_ms;
      for (int pass = 0; pass < 3; ++pass) {
        discrete_ms.push_back(UpdateMs(sc.dims, sc.adversary, rule, f, nullptr, 0, false));
        continuous_ms.push_back(UpdateMs(sc.dims, sc.adversary, rule, f, nullptr, 0, true));
      }
      const double d = Median(discrete_ms), c = Median(continuous_ms);
      std::fprintf(stderr,
                   "%-14s continuous %-8s update %7.2f ms/round, discrete %7.2f: %.3fx\n",
                   sc.name.c_str(), algo.c_str(), c, d, c / d);
      absl::StrAppendFormat(&json,
                            "%s{\"scenario\":\"%s\",\"threads\":1,\"algorithm\":\"%s\","
                            "\"continuous_update_ms\":%.3f,\"discrete_update_ms\":%.3f,"
                            "\"continuous_over_discrete\":%.3f}",
                            sep(), sc.name, algo, c, d, c / d);
    }
  }
  json += "]}";
  std::printf("%s\n", json.c_str());
  if (!f.json_out.empty()) std::ofstream(f.json_out) << json << "\n";
  return 0;
}

}  // namespace
}  // namespace rmarl::bench

int main(int argc, char** argv) { return rmarl::bench::Main(argc, argv); }
