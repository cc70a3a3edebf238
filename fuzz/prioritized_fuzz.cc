// Harness: a stateful sequence of Insert, Sample and UpdatePriorities calls, decoded from the
// input, on a small table with the prioritized sampler (and its sequence table: several
// actors, gaps, accept_gap, duplicates). Every row's values are its global key, so each
// sampled row proves where it came from. Properties: sampled keys are live and match their
// rows, probabilities lie in (0, 1] and sum to 1 over the live rows, UpdatePriorities
// accounts for every key or refuses the call, and the table's size and counters agree.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#include "absl/time/clock.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "envs/scenario.h"
#include "base/rng.h"
#include "fuzz/fuzz_util.h"
#include "fuzz/table_checks.h"
#include "replay/sampler.h"
#include "replay/table.h"

namespace rmarl::fuzz {
namespace {

constexpr int64_t kCapacity = 16;
constexpr int64_t kMaxChunk = 8;

// The input is an op stream read by FuzzedDataProvider (integers from its end, bytes from
// its front), so any bytes decode to calls: the seeds are fixed random streams of a few
// lengths, from short sequences to ones that wrap the table several times.
Seeds MakeSeeds() {
  Seeds seeds;
  Rng rng(2026);
  for (int len : {16, 64, 256, 1024, 4096}) {
    std::string bytes(static_cast<size_t>(len), '\0');
    for (char& b : bytes) b = static_cast<char>(rng.UniformInt(256));
    seeds.emplace_back("ops_" + std::to_string(len), bytes);
  }
  return seeds;
}

struct Harness {
  explicit Harness(replay::PrioritizedSampler** sampler) {
    replay::TableOptions o;
    static const v1::Schema* schema =
        new v1::Schema(SchemaOf((*envs::CreateScenario("simple_spread"))->info()));
    o.schema = *schema;
    o.capacity = kCapacity;
    o.max_chunk_transitions = kMaxChunk;
    o.max_actors = 3;
    o.max_sequence_gap = 4;
    o.rate_limiter.samples_per_insert = 1;
    o.rate_limiter.min_size_to_sample = 1;
    o.rate_limiter.error_buffer = 1e15;
    o.make_sampler = [sampler](int64_t capacity) {
      auto s = std::make_unique<replay::PrioritizedSampler>(capacity, 0.6);
      *sampler = s.get();
      return s;
    };
    table = *replay::Table::Create(o);
    batch = std::make_unique<ColumnBuffers>(table->columns(), kCapacity);
  }

  void Insert(FuzzedDataProvider& in) {
    const uint64_t actor = in.ConsumeIntegralInRange<uint64_t>(1, 4);
    const uint64_t incarnation = in.ConsumeIntegralInRange<uint64_t>(1, 2);
    const uint64_t sequence = in.ConsumeIntegral<uint8_t>();
    const int64_t rows = in.ConsumeIntegralInRange<int64_t>(0, kMaxChunk + 1);
    const bool accept_gap = in.ConsumeBool();
    v1::ReplayInfo before;
    table->FillInfo(&before);
    const uint64_t key0 = before.total_inserts();
    v1::TransitionColumns columns;
    const std::vector<char*> cols = AllocateColumns(table->options().schema, rows, &columns);
    const std::vector<ColumnSpec>& specs = table->columns();
    for (size_t c = 0; c < cols.size(); ++c) {
      for (int64_t r = 0; r < rows * specs[c].width; ++r) {
        const float v = c + 2 >= cols.size() ? 0.0f : static_cast<float>(key0 + r / specs[c].width);
        std::memcpy(cols[c] + r * sizeof(float), &v, sizeof(float));
      }
    }
    absl::StatusOr<ColumnsView> view =
        ViewColumns(table->options().schema, columns, /*max_rows=*/1 << 20);
    if (!view.ok()) {
      FUZZ_CHECK(rows == 0);
      return;
    }
    absl::StatusOr<replay::InsertResult> r =
        table->Insert({actor, incarnation, sequence}, accept_gap, *view, absl::Now());
    v1::ReplayInfo after;
    table->FillInfo(&after);
    const bool stored = r.ok() && !r->duplicate;
    FUZZ_CHECK(after.total_inserts() == key0 + (stored ? static_cast<uint64_t>(rows) : 0));
    if (!r.ok()) FUZZ_CHECK(rows > kMaxChunk || !r.status().message().empty());
    if (r.ok() && r->duplicate) FUZZ_CHECK(after.duplicate_chunks() == before.duplicate_chunks() + 1);
  }

  void Sample(FuzzedDataProvider& in) {
    const int64_t n = in.ConsumeIntegralInRange<int64_t>(1, kCapacity);
    replay::SampledKeys keys;
    absl::StatusOr<std::pair<uint64_t, int64_t>> r =
        table->Sample(n, absl::Now(), batch->dest, nullptr, &keys);
    if (!r.ok()) return;  // Empty table or the limiter: refused, nothing drawn.
    const auto [inserts, size] = *r;
    FUZZ_CHECK(size >= 1 && size <= kCapacity);
    FUZZ_CHECK(keys.keys.size() == static_cast<size_t>(n));
    FUZZ_CHECK(keys.probabilities.size() == static_cast<size_t>(n));
    for (int64_t k = 0; k < n; ++k) {
      const uint64_t key = keys.keys[k];
      FUZZ_CHECK(key < inserts && key >= inserts - static_cast<uint64_t>(size));
      FUZZ_CHECK(batch->storage[0][static_cast<size_t>(k * table->columns()[0].width)] ==
                 static_cast<float>(key));
      FUZZ_CHECK(keys.probabilities[k] > 0 && keys.probabilities[k] <= 1);
    }
    last_keys = keys.keys;
  }

  void Update(FuzzedDataProvider& in, bool mismatch) {
    const size_t m = in.ConsumeIntegralInRange<size_t>(0, 2 * kCapacity);
    std::vector<uint64_t> keys;
    std::vector<double> priorities;
    for (size_t k = 0; k < m; ++k) {
      keys.push_back(in.ConsumeBool() && !last_keys.empty()
                         ? last_keys[k % last_keys.size()]
                         : in.ConsumeIntegral<uint64_t>());
      priorities.push_back(in.ConsumeBool() ? in.ConsumeFloatingPoint<double>()
                                            : in.ConsumeProbability<double>() * 10);
    }
    if (mismatch) priorities.push_back(1.0);
    absl::StatusOr<replay::UpdatePrioritiesResult> r = table->UpdatePriorities(keys, priorities);
    bool valid = !mismatch;
    for (double p : priorities) valid = valid && std::isfinite(p) && p >= 0 && p <= replay::kMaxPriority;
    FUZZ_CHECK(r.ok() == valid);
    if (r.ok()) FUZZ_CHECK(r->updated + r->stale == static_cast<int64_t>(m));
  }

  void CheckProbabilities(const replay::PrioritizedSampler& sampler) {
    v1::ReplayInfo info;
    table->FillInfo(&info);
    const int64_t size = info.size();
    FUZZ_CHECK(size == table->size());
    if (size == 0) return;
    const uint64_t oldest = info.total_inserts() - static_cast<uint64_t>(size);
    double sum = 0;
    for (int64_t k = 0; k < size; ++k) {
      const double p = sampler.Probability(static_cast<int64_t>((oldest + k) % kCapacity), size);
      FUZZ_CHECK(p >= 0 && p <= 1);
      sum += p;
    }
    FUZZ_CHECK(std::fabs(sum - 1.0) < 1e-9);
  }

  std::unique_ptr<replay::Table> table;
  std::unique_ptr<ColumnBuffers> batch;
  std::vector<uint64_t> last_keys;
};

int TestOne(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  rmarl::replay::PrioritizedSampler* sampler = nullptr;
  Harness h(&sampler);
  FUZZ_CHECK(sampler != nullptr);
  for (int op = 0; op < 32 && in.remaining_bytes() > 0; ++op) {
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0: h.Insert(in); break;
      case 1: h.Sample(in); break;
      case 2: h.Update(in, /*mismatch=*/false); break;
      default: h.Update(in, /*mismatch=*/true); break;
    }
  }
  // Single-threaded here, so reading the table's sampler directly is safe.
  h.CheckProbabilities(*sampler);
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
