// replay_bench: replay server throughput over loopback gRPC, beside a bare echo service's
// throughput for messages of the same size measured in the same run.
//
//   insert: transitions/s of simple_spread-sized transitions (512 B) in chunks, with 1, 4 and
//           8 concurrent Insert streams (each keeps up to --window chunks unacked);
//   sample: batches/s of --batch transitions on one Sample stream;
//   memory: resident set of this process (server, client and echo service together) with
//           1e6 transitions stored, against their raw payload;
//   tls:    with --credentials=DIR (scripts/make-certs.sh DIR), insert and sample again
//           against a second replay server with mutual TLS and tokens (the admin
//           credential), alternating with the plaintext server rep by rep: TLS/plaintext.
// The rate limiter is configured never to block: this measures the data path. Each figure is
// the median of --reps runs; each ratio is taken within a run. Table on stderr, JSON on stdout.
//
// usage: replay_bench [--transitions=N] [--chunk=640] [--batch=1024] [--batches=N]
//                     [--reps=3] [--window=8] [--json_out=FILE] [--credentials=DIR]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "bench/bench_util.h"
#include "codec/columnar.h"
#include "config/config.h"
#include "echo.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "replay/client.h"
#include "replay/server.h"

namespace rmarl::bench {
namespace {

struct Flags {
  int64_t transitions = 2'000'000;
  int64_t chunk = 640;
  int64_t batch = 1024;
  int64_t batches = 2000;
  int64_t reps = 3;
  int64_t window = 8;
  std::string json_out;
  std::string credentials;  // make-certs.sh output: also measure TLS + tokens.
};

class EchoService final : public Echo::Service {
 public:
  grpc::Status Push(grpc::ServerContext*,
                    grpc::ServerReaderWriter<BlobAck, Blob>* stream) override {
    Blob blob;
    BlobAck ack;
    while (stream->Read(&blob)) {
      ack.set_sequence(blob.sequence());
      if (!stream->Write(ack)) break;
    }
    return grpc::Status::OK;
  }
  grpc::Status Pull(grpc::ServerContext*, const PullRequest* request,
                    grpc::ServerWriter<Blob>* writer) override {
    Blob blob;
    for (int64_t i = 0; i < request->count(); ++i) {
      // A fresh payload per message, as the replay server fills each batch anew.
      blob.mutable_data()->assign(static_cast<size_t>(request->bytes()), static_cast<char>(i));
      blob.set_sequence(i);
      if (!writer->Write(blob)) break;
    }
    return grpc::Status::OK;
  }
};

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Sends `chunks` messages on a bidi stream keeping up to `window` unacked; returns false on error.
template <typename Stream, typename Req, typename Ack, typename SetSeq>
bool Pump(Stream& stream, Req& request, int64_t chunks, int64_t window, SetSeq set_seq) {
  Ack ack;
  int64_t acked = 0;
  for (int64_t i = 0; i < chunks; ++i) {
    set_seq(request, i);
    if (!stream->Write(request)) return false;
    if (i + 1 - acked > window) {
      if (!stream->Read(&ack)) return false;
      ++acked;
    }
  }
  stream->WritesDone();
  while (acked < chunks && stream->Read(&ack)) ++acked;
  return stream->Finish().ok() && acked == chunks;
}

double InsertRate(replay::ReplayClient& client, const v1::InsertRequest& prototype, int streams,
                  int64_t transitions, int64_t window, uint64_t actor_base) {
  const int64_t rows = prototype.chunk().columns().done().shape(0);
  const int64_t chunks_per_stream = std::max<int64_t>(1, transitions / rows / streams);
  std::vector<std::thread> threads;
  std::atomic<bool> ok{true};
  const auto start = std::chrono::steady_clock::now();
  for (int s = 0; s < streams; ++s) {
    threads.emplace_back([&, s] {
      v1::InsertRequest request = prototype;
      request.mutable_chunk()->set_actor_id(actor_base + s);
      grpc::ClientContext context;
      auto stream = client.stub().Insert(&context);
      ok = ok && Pump<decltype(stream), v1::InsertRequest, v1::InsertAck>(
                     stream, request, chunks_per_stream, window,
                     [](v1::InsertRequest& r, int64_t i) { r.mutable_chunk()->set_sequence(i); });
    });
  }
  for (auto& t : threads) t.join();
  const double elapsed = Seconds(start);
  if (!ok) std::fprintf(stderr, "insert run failed\n");
  return static_cast<double>(chunks_per_stream * streams * rows) / elapsed;
}

double EchoPushRate(Echo::Stub& stub, int64_t bytes, int64_t rows, int streams, int64_t transitions,
                    int64_t window) {
  const int64_t chunks_per_stream = std::max<int64_t>(1, transitions / rows / streams);
  std::vector<std::thread> threads;
  const auto start = std::chrono::steady_clock::now();
  for (int s = 0; s < streams; ++s) {
    threads.emplace_back([&] {
      Blob blob;
      blob.mutable_data()->assign(static_cast<size_t>(bytes), '\1');
      grpc::ClientContext context;
      auto stream = stub.Push(&context);
      Pump<decltype(stream), Blob, BlobAck>(stream, blob, chunks_per_stream, window,
                                            [](Blob& b, int64_t i) { b.set_sequence(i); });
    });
  }
  for (auto& t : threads) t.join();
  return static_cast<double>(chunks_per_stream * streams * rows) / Seconds(start);
}

double SampleRate(replay::ReplayClient& client, int64_t batch, int64_t batches) {
  grpc::ClientContext context;
  v1::SampleRequest request;
  request.set_batch_size(static_cast<int32_t>(batch));
  request.set_num_batches(batches);
  const auto start = std::chrono::steady_clock::now();
  auto reader = client.stub().Sample(&context, request);
  v1::SampleBatch out;
  int64_t got = 0;
  while (reader->Read(&out)) ++got;
  const grpc::Status s = reader->Finish();
  if (!s.ok() || got != batches)
    std::fprintf(stderr, "sample run failed: %s\n", s.error_message().c_str());
  return static_cast<double>(got) / Seconds(start);
}

double EchoPullRate(Echo::Stub& stub, int64_t bytes, int64_t batches) {
  grpc::ClientContext context;
  PullRequest request;
  request.set_bytes(bytes);
  request.set_count(batches);
  const auto start = std::chrono::steady_clock::now();
  auto reader = stub.Pull(&context, request);
  Blob blob;
  int64_t got = 0;
  while (reader->Read(&blob)) ++got;
  reader->Finish();
  return static_cast<double>(got) / Seconds(start);
}

int64_t ResidentBytes() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (absl::StartsWith(line, "VmRSS:")) {
      int64_t kb = 0;
      if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(line.substr(6, line.size() - 9)), &kb)) {
        return 0;
      }
      return kb * 1024;
    }
  }
  return 0;
}

struct Figure {
  std::string name;
  double replay = 0, raw = 0, ratio = 0;  // Medians; ratio = median of per-run ratios.
  std::string unit;
  std::string baseline = "raw_grpc";  // What `raw` is: a bare echo service, or "plaintext".
};

// Prints a figure as soon as it is measured (progress for a run of a few minutes).
void Report(const Figure& g) {
  std::fprintf(stderr, "%-22s replay %12.0f %-14s %-9s %12.0f   ratio %.2f\n", g.name.c_str(),
               g.replay, g.unit.c_str(), g.baseline.c_str(), g.raw, g.ratio);
}

int Main(int argc, char** argv) {
  Flags f;
  if (!ParseFlags(argc, argv,
                  {{"--transitions", &f.transitions},
                   {"--chunk", &f.chunk},
                   {"--batch", &f.batch},
                   {"--batches", &f.batches},
                   {"--reps", &f.reps},
                   {"--window", &f.window}},
                  {{"--json_out", &f.json_out}, {"--credentials", &f.credentials}},
                  "replay_bench [--transitions=N] [--chunk=640] [--batch=1024] [--batches=N] "
                  "[--reps=3] [--window=8] [--json_out=FILE] [--credentials=DIR]")) {
    return 2;
  }
  const std::string dir = std::filesystem::temp_directory_path() / "rmarl_replay_bench";
  std::filesystem::remove_all(dir);
  replay::ReplayServerOptions options;
  absl::StatusOr<v1::ExperimentConfig> config = ParseExperimentConfig(
      "", {"replay.capacity=1000000", absl::StrCat("replay.max_chunk_transitions=", f.chunk),
           absl::StrCat("actors.chunk_transitions=", f.chunk), "replay.checkpoint_interval_s=0",
           "replay.rate_limiter.samples_per_insert=1",
           "replay.rate_limiter.min_size_to_sample=1024", "replay.rate_limiter.error_buffer=1e15"});
  if (!config.ok()) {
    std::fprintf(stderr, "%s\n", config.status().ToString().c_str());
    return 1;
  }
  options.config = *config;
  options.listen = "127.0.0.1:0";
  options.checkpoint_dir = dir;
  auto server = replay::ReplayServer::Start(options);
  if (!server.ok()) {
    std::fprintf(stderr, "%s\n", server.status().ToString().c_str());
    return 1;
  }
  EchoService echo;
  int echo_port = 0;
  grpc::ServerBuilder builder;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &echo_port);
  ConfigureServer(RpcOptions(), &builder);  // The replay server's transport settings.
  builder.RegisterService(&echo);
  std::unique_ptr<grpc::Server> echo_server = builder.BuildAndStart();
  replay::ReplayClient client(absl::StrCat("127.0.0.1:", (*server)->port()));
  auto echo_stub = Echo::NewStub(MakeChannel(absl::StrCat("127.0.0.1:", echo_port)));

  const v1::Schema schema = (*server)->table().options().schema;
  const int64_t row_bytes = BytesPerTransition(schema);
  v1::InsertRequest prototype;
  *prototype.mutable_chunk()->mutable_schema() = schema;
  prototype.mutable_chunk()->set_incarnation(1);
  AllocateColumns(schema, f.chunk, prototype.mutable_chunk()->mutable_columns());  // Zeros.
  const int64_t chunk_bytes = static_cast<int64_t>(prototype.ByteSizeLong());

  std::vector<Figure> figures;
  std::string table_json;
  uint64_t actor = 1;
  for (int streams : {1, 4, 8}) {
    std::vector<double> rep, raw, ratio;
    for (int64_t r = 0; r < f.reps; ++r) {
      rep.push_back(InsertRate(client, prototype, streams, f.transitions, f.window, actor));
      actor += streams;
      raw.push_back(
          EchoPushRate(*echo_stub, chunk_bytes, f.chunk, streams, f.transitions, f.window));
      ratio.push_back(rep.back() / raw.back());
    }
    figures.push_back({absl::StrCat("insert_", streams, "_streams"), Median(rep), Median(raw),
                       Median(ratio), "transitions/s"});
    Report(figures.back());
  }
  const int64_t stored = (*server)->table().size();
  const int64_t rss = ResidentBytes();
  std::vector<double> rep, raw, ratio;
  const int64_t batch_bytes = f.batch * row_bytes;
  for (int64_t r = 0; r < f.reps; ++r) {
    rep.push_back(SampleRate(client, f.batch, f.batches));
    raw.push_back(EchoPullRate(*echo_stub, batch_bytes, f.batches));
    ratio.push_back(rep.back() / raw.back());
  }
  figures.push_back({absl::StrCat("sample_batch_", f.batch), Median(rep), Median(raw),
                     Median(ratio), "batches/s"});
  Report(figures.back());
  {  // The table alone, in process: how much of a Sample's time is the draw itself.
    v1::TransitionColumns columns;
    const std::vector<char*> dest = AllocateColumns(schema, f.batch, &columns);
    const auto start = std::chrono::steady_clock::now();
    for (int64_t b = 0; b < f.batches; ++b) {
      if (!(*server)->table().Sample(f.batch, absl::Now() + absl::Seconds(10), dest).ok()) return 1;
    }
    const double in_process = f.batches / Seconds(start);
    std::fprintf(stderr, "%-20s table alone %9.0f batches/s (no gRPC)\n", "sample_in_process",
                 in_process);
    absl::StrAppendFormat(&table_json, ",\"table_sample_batches_per_s\":%.0f", in_process);
  }

  // A checkpoint of the full table while nothing else runs: its cost and the longest lock.
  absl::StatusOr<v1::CheckpointInfo> ckpt = client.Checkpoint(absl::Minutes(5));
  if (ckpt.ok()) {
    std::fprintf(stderr,
                 "checkpoint: %lld transitions, %.0f MiB in %lld ms, longest table lock %lld us\n",
                 static_cast<long long>(ckpt->transitions()), ckpt->bytes() / double(1 << 20),
                 static_cast<long long>(ckpt->duration_ms()),
                 static_cast<long long>(ckpt->max_lock_hold_us()));
    absl::StrAppendFormat(&table_json,
                          ",\"checkpoint\":{\"transitions\":%d,\"bytes\":%d,\"duration_ms\":%d,"
                          "\"max_lock_hold_us\":%d}",
                          ckpt->transitions(), ckpt->bytes(), ckpt->duration_ms(),
                          ckpt->max_lock_hold_us());
  }
  if (!f.credentials.empty()) {
    // The same server with mutual TLS and tokens; plaintext and TLS alternate rep by rep, so
    // each ratio compares neighbours in time.
    const std::string& c = f.credentials;
    replay::ReplayServerOptions secure = options;
    secure.checkpoint_dir = dir + "/tls";
    v1::SecurityConfig* sec = secure.config.mutable_security();
    sec->set_tls_cert(c + "/replay.pem");
    sec->set_tls_key(c + "/replay.key");
    sec->set_tls_ca(c + "/ca.pem");
    sec->set_tokens_file(c + "/tokens.txt");
    auto tls_server = replay::ReplayServer::Start(secure);
    v1::SecurityConfig admin;
    admin.set_tls_cert(c + "/admin.pem");
    admin.set_tls_key(c + "/admin.key");
    admin.set_tls_ca(c + "/ca.pem");
    admin.set_token_file(c + "/admin.token");
    absl::StatusOr<ClientSecurity> client_security = ClientSecurityFrom(admin);
    if (!tls_server.ok() || !client_security.ok()) {
      std::fprintf(stderr, "--credentials: %s\n",
                   (!tls_server.ok() ? tls_server.status() : client_security.status())
                       .ToString()
                       .c_str());
      return 1;
    }
    RpcOptions rpc;
    rpc.security = *client_security;
    replay::ReplayClient tls_client(absl::StrCat("localhost:", (*tls_server)->port()), rpc);
    for (int streams : {1, 4, 8}) {
      std::vector<double> plain, tls, tls_ratio;
      for (int64_t r = 0; r < f.reps; ++r) {
        plain.push_back(InsertRate(client, prototype, streams, f.transitions, f.window, actor));
        tls.push_back(InsertRate(tls_client, prototype, streams, f.transitions, f.window, actor));
        actor += streams;
        tls_ratio.push_back(tls.back() / plain.back());
      }
      figures.push_back({absl::StrCat("tls_insert_", streams, "_streams"), Median(tls),
                         Median(plain), Median(tls_ratio), "transitions/s", "plaintext"});
      Report(figures.back());
    }
    std::vector<double> plain, tls, tls_ratio;
    for (int64_t r = 0; r < f.reps; ++r) {
      plain.push_back(SampleRate(client, f.batch, f.batches));
      tls.push_back(SampleRate(tls_client, f.batch, f.batches));
      tls_ratio.push_back(tls.back() / plain.back());
    }
    figures.push_back({absl::StrCat("tls_sample_batch_", f.batch), Median(tls), Median(plain),
                       Median(tls_ratio), "batches/s", "plaintext"});
    Report(figures.back());
    (void)(*tls_server)->Shutdown();
  }
  std::string json = absl::StrFormat(
      "{\"benchmark\":\"replay_bench\",\"transport\":\"loopback gRPC\",\"scenario\":\"%s\","
      "\"bytes_per_transition\":%d,\"chunk_transitions\":%d,\"chunk_bytes\":%d,\"batch\":%d,"
      "\"reps\":%d,\"results\":[",
      schema.scenario(), row_bytes, f.chunk, chunk_bytes, f.batch, f.reps);
  for (size_t i = 0; i < figures.size(); ++i) {
    const Figure& g = figures[i];
    absl::StrAppendFormat(
        &json,
        "%s{\"name\":\"%s\",\"unit\":\"%s\",\"replay\":%.0f,\"%s\":%.0f,\"ratio\":%.3f}",
        i ? "," : "", g.name, g.unit, g.replay, g.baseline, g.raw, g.ratio);
  }
  const double payload = static_cast<double>(stored) * row_bytes;
  std::fprintf(
      stderr, "memory: %lld transitions stored, payload %.1f MiB, process RSS %.1f MiB (%.3fx)\n",
      static_cast<long long>(stored), payload / (1 << 20), rss / double(1 << 20), rss / payload);
  absl::StrAppendFormat(&json,
                        "]%s,\"memory\":{\"stored_transitions\":%d,\"payload_bytes\":%.0f,"
                        "\"process_rss_bytes\":%d,\"rss_over_payload\":%.3f}}",
                        table_json, stored, payload, rss, rss / payload);
  std::printf("%s\n", json.c_str());
  if (!f.json_out.empty()) std::ofstream(f.json_out) << json << "\n";
  echo_server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(250));
  (void)(*server)->Shutdown();
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace
}  // namespace rmarl::bench

int main(int argc, char** argv) { return rmarl::bench::Main(argc, argv); }
