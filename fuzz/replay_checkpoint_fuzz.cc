// Harness: a replay checkpoint file restored into a small table (RestoreCheckpoint). The
// first input byte picks a mode: odd recomputes the file's CRC-32 after mutation, so that
// the parser behind the checksum (header, blocks, counters) is reached too; even keeps it.
// Properties: nothing crashes; a restored table holds at most its capacity, only finite
// values with done/time_limit 0 or 1, can be sampled, and writes a checkpoint that restores
// to the same state.
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "absl/time/clock.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "envs/scenario.h"
#include "fuzz/fuzz_util.h"
#include "fuzz/real_data.h"
#include "fuzz/table_checks.h"
#include "replay/checkpoint.h"
#include "replay/table.h"
#include "rmarl/v1/checkpoint.pb.h"

namespace rmarl::fuzz {
namespace {

constexpr int64_t kCapacity = 64;

std::unique_ptr<replay::Table> NewTable() {
  replay::TableOptions o;
  static const v1::Schema* schema =
      new v1::Schema(SchemaOf((*envs::CreateScenario("simple_spread"))->info()));
  o.schema = *schema;
  o.capacity = kCapacity;
  o.max_chunk_transitions = kCapacity;
  o.rate_limiter.samples_per_insert = 1;
  o.rate_limiter.min_size_to_sample = 1;
  o.rate_limiter.error_buffer = 1e15;
  return *replay::Table::Create(o);
}

const std::string& WorkDir() {
  static const std::string* dir = new std::string(ScratchSubdir("ckpt"));
  return *dir;
}

Seeds MakeSeeds() {
  Seeds seeds;
  // 0 rows, a partly filled table, and one that wrapped (evictions, two actors).
  for (int fill : {0, 1, 3}) {
    std::unique_ptr<replay::Table> table = NewTable();
    int actor = 1;
    for (const v1::TransitionChunk& chunk : RealChunks("simple_spread", 4, 8, fill, 5 + fill)) {
      const ColumnsView view = *ViewColumns(chunk.schema(), chunk.columns(), kCapacity);
      (void)table->Insert({static_cast<uint64_t>(actor), 1, chunk.sequence()}, false, view,
                          absl::Now());
      actor = 3 - actor;
    }
    const std::string dir = WorkDir() + "/seed";
    (void)*replay::WriteCheckpoint(*table, dir, /*rows_per_block=*/16);
    const std::string file = ReadFileOrDie(dir + "/" + replay::kCheckpointFile);
    seeds.emplace_back("ckpt_" + std::to_string(fill) + "_keep_crc", std::string("\x00", 1) + file);
    seeds.emplace_back("ckpt_" + std::to_string(fill) + "_fix_crc", std::string("\x01", 1) + file);
  }
  return seeds;
}

// The file with its trailer's CRC-32 recomputed over everything before the trailer (as the
// writer does); unchanged when the end marker or trailer cannot be found.
std::string FixCrc(std::string file) {
  if (file.size() < 32) return file;
  uint64_t len;
  std::memcpy(&len, file.data() + file.size() - 16, 8);
  if (len > 1024 || len > file.size() - 32) return file;
  const size_t trailer_at = file.size() - 16 - len;
  v1::ReplayCheckpointTrailer trailer;
  if (!trailer.ParseFromArray(file.data() + trailer_at, static_cast<int>(len))) return file;
  trailer.set_crc32(static_cast<uint32_t>(
      crc32_z(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(file.data()), trailer_at)));
  const std::string end = file.substr(file.size() - 8);
  const std::string bytes = trailer.SerializeAsString();
  const uint64_t new_len = bytes.size();
  file.resize(trailer_at);
  file += bytes;
  file.append(reinterpret_cast<const char*>(&new_len), 8);
  file += end;
  return file;
}

void WriteFile(const std::string& path, const std::string& bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  FUZZ_CHECK(f != nullptr);
  FUZZ_CHECK(std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size());
  std::fclose(f);
}

int TestOne(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::string file(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) file = FixCrc(std::move(file));
  const std::string path = WorkDir() + "/in.ckpt";
  WriteFile(path, file);
  std::unique_ptr<replay::Table> table = NewTable();
  const absl::Status s = replay::RestoreCheckpoint(path, table.get());
  if (!s.ok()) {
    FUZZ_CHECK(!s.message().empty());
    return 0;  // The server refuses to start on this file.
  }
  FUZZ_CHECK(table->size() >= 0 && table->size() <= kCapacity);
  CheckTableRows(*table, kCapacity, HUGE_VAL);
  v1::ReplayInfo info;
  table->FillInfo(&info);
  if (table->size() > 0) {
    ColumnBuffers batch(table->columns(), 4);
    (void)table->Sample(4, absl::Now(), batch.dest);  // The limiter may refuse; it must not crash.
  }
  // Written again and restored, the state is the same.
  const std::string dir = WorkDir() + "/again";
  absl::StatusOr<v1::CheckpointInfo> written = replay::WriteCheckpoint(*table, dir, 16);
  FUZZ_CHECK(written.ok());
  std::unique_ptr<replay::Table> again = NewTable();
  FUZZ_CHECK(replay::RestoreCheckpoint(written->path(), again.get()).ok());
  v1::ReplayInfo a, b;
  table->FillInfo(&a);
  again->FillInfo(&b);
  FUZZ_CHECK(a.size() == b.size() && a.total_inserts() == b.total_inserts());
  FUZZ_CHECK(a.actors_size() == b.actors_size());
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
