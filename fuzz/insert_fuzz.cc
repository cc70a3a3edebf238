// Harness: a wire InsertRequest (chunk decode, schema and value checks, sequence table) into
// ReplayServiceImpl::HandleInsert on a small table. Properties: nothing crashes; an accepted
// chunk grows the table by its rows and its repeat is acked as a duplicate; a refused one
// leaves the table as it was; every stored value is finite, within limits.max_abs_value,
// and done/time_limit are 0 or 1.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "absl/time/clock.h"
#include "codec/columnar.h"
#include "envs/scenario.h"
#include "fuzz/fuzz_util.h"
#include "fuzz/real_data.h"
#include "fuzz/table_checks.h"
#include "replay/service.h"
#include "replay/table.h"

namespace rmarl::fuzz {
namespace {

constexpr int64_t kCapacity = 64;
constexpr int64_t kMaxChunk = 32;

Seeds MakeSeeds() {
  Seeds seeds;
  int k = 0;
  for (const auto& [games, steps] : {std::pair{1, 1}, std::pair{2, 4}, std::pair{4, 8}}) {
    for (v1::TransitionChunk& chunk : RealChunks("simple_spread", games, steps, 2, 11 + k)) {
      v1::InsertRequest request;
      *request.mutable_chunk() = std::move(chunk);
      request.set_accept_gap(k % 2 == 1);
      seeds.emplace_back("chunk_" + std::to_string(k++), request.SerializeAsString());
    }
  }
  return seeds;
}

const v1::Schema& SpreadSchema() {
  static const v1::Schema* schema =
      new v1::Schema(SchemaOf((*envs::CreateScenario("simple_spread"))->info()));
  return *schema;
}

int TestOne(const uint8_t* data, size_t size) {
  v1::InsertRequest request;
  if (!request.ParseFromArray(data, static_cast<int>(size))) return 0;
  replay::TableOptions options;
  options.schema = SpreadSchema();
  options.capacity = kCapacity;
  options.max_chunk_transitions = kMaxChunk;
  options.max_actors = 4;
  options.max_sequence_gap = 1000;
  options.rate_limiter.samples_per_insert = 1;
  options.rate_limiter.min_size_to_sample = 1;
  options.rate_limiter.error_buffer = 1e12;
  std::unique_ptr<replay::Table> table = *replay::Table::Create(options);
  replay::ServiceLimits limits;
  limits.max_abs_value = 1e6;
  replay::ReplayServiceImpl service(table.get(), absl::Milliseconds(1), nullptr, nullptr, limits);
  const absl::Time now = absl::Now();  // Never wait: a full limiter refuses at once.
  const Caller open_caller;  // An open-mode server's caller: an unnamed admin.

  const v1::InsertAck first = service.HandleInsert(request, now, open_caller);
  const int64_t after_first = table->size();
  if (first.status().code() == 0) {
    FUZZ_CHECK(!first.duplicate());
    FUZZ_CHECK(after_first > 0 && after_first <= kCapacity);
    const v1::InsertAck again = service.HandleInsert(request, now, open_caller);
    FUZZ_CHECK(again.status().code() == 0 && again.duplicate());
    FUZZ_CHECK(table->size() == after_first);
  } else {
    FUZZ_CHECK(after_first == 0);
    FUZZ_CHECK(!first.status().message().empty());
  }
  // The next chunk of the same writer, as an actor sends it.
  request.mutable_chunk()->set_sequence(request.chunk().sequence() + 1);
  (void)service.HandleInsert(request, now, open_caller);
  CheckTableRows(*table, kCapacity, limits.max_abs_value);
  v1::ReplayInfo info;
  table->FillInfo(&info);
  FUZZ_CHECK(info.size() == table->size());
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
