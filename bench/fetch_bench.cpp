// Fetching a stored run (issue 20): a 30-channel, 12,001-sample record (60 s at 200 Hz,
// 2.9 MB of float64), p50 / p99 / max of the whole fetch, idle and while another thread keeps
// writing, with the store's read pool of 2 connections (the default):
//   uploads:        measured runs uploaded one after the other (single runs: each upload one
//                   write transaction of 2.9 MB, no decomposition);
//   decompositions: decompositions of 60 parts (5.8 MB, the shape the test bed's analyzer
//                   stores for a 30-channel pair) written one after the other by a second
//                   Store on the same file (the store's own write code, claim then complete,
//                   from a second connection: the write load without the analysis);
//   pair uploads:   pairs uploaded, each completed pair decomposed and written by the
//                   server's own work pool (uploads and decompositions mixed).
//   core: in-process ServiceCore (SineEngine, HalfSumAnalyzer from server/core/test_doubles.hpp):
//         "whole" is read_whole_run_channels (every channel in one snapshot, stored bytes, as
//         the gRPC handler reads them); "by channel" is run_channels + read_run_channel of
//         each channel (decoded, as the HTTP gateway and the comparisons read them);
//   gRPC: StreamSeries of every channel from the server test bed (the real serve code) on
//         loopback, read to the end by a client thread of this process (default chunks, and
//         chunks of 8192 samples, the default before 2026-12-22).
// Idle rows also give the CPU time per fetch (this process; and the server's, from /proc);
// gRPC rows the time to the first message as well.
// Not a Google Benchmark: it prints a markdown table for bench/RESULTS.md. Run it with
// ./scripts/dev bench or build/bench/fetch_bench [FETCHES] (default 200 per row).
// `fetch_bench FETCHES grpc` gives the gRPC rows only (BASINTWIN_BIN_DIR=OTHER/bin: another
// build's test bed, e.g. from before a change, measured with this client and these loads).
// `fetch_bench COUNT uploads` measures the uploads alone (upload_rows).
// `fetch_bench FETCHES profile` only fetches over gRPC, idle, FETCHES times, after printing
// the test bed's pid and pausing 2 s (attach `perf record -g -p PID` then).
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <malloc.h>
#include <sys/resource.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "basintwin/v1/runs.grpc.pb.h"
#include "server/core/service.hpp"
#include "server/core/test_doubles.hpp"
#include "server/executor/executor.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/grpc_upload.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"

namespace bs = basintwin::server;
namespace v1 = basintwin::v1;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

// The record's shape: 30 channels of 12,001 samples, or (`fetch_bench FETCHES grpc
// CHANNELS`) the same 360,030 samples in CHANNELS channels (a divisor: 6 channels of 60,005
// samples are 6 messages of 480 KB instead of 30 of 96 KB, the stream a message holding
// several channels would give).
constexpr std::size_t kTotalSamples = 360030;
int record_channels = 30;
std::size_t record_samples = kTotalSamples / 30;

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

std::string format_ms(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f ms", value);
  return text;
}

struct Latencies {
  std::vector<double> ms;
  double percentile(double p) {
    if (ms.empty()) return 0.0;
    std::sort(ms.begin(), ms.end());
    const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(ms.size())));
    return ms[std::min(ms.size() - 1, rank == 0 ? 0 : rank - 1)];
  }
};

// CPU time [ms] used so far by this process, and by process `pid` (from /proc, in clock
// ticks of 10 ms: enough over a few hundred fetches).
double own_cpu_ms() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) * 1e3 +
         (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e3;
}

double process_cpu_ms(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string field;
  double ticks = 0.0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14 || i == 15) ticks += std::stod(field);  // utime, stime
  }
  return ticks * 1e3 / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// A write load: its name in the table and one write (run back to back on another thread).
struct WriteLoad {
  std::string name;
  std::function<void()> write;
};

// What a fetch returned: the samples, and for a stream the time to its first message [ms]
// (-1 for the in-process reads).
struct Fetched {
  std::size_t values = 0;
  double first_ms = -1.0;
};

std::string first_message(Latencies& first) {
  if (first.ms.empty() || first.ms.front() < 0.0) return "";
  char text[64];
  std::snprintf(text, sizeof text, "; first message p50 %.1f ms, p99 %.1f ms",
                first.percentile(0.5), first.percentile(0.99));
  return text;
}

// Runs fetch() `count` times idle, then `count` times while each load's write runs in a loop
// on another thread; prints a table row for each. The idle row also gives the CPU time per
// fetch of this process and of the server process `server` (> 0: a separate process).
void measure(const std::string& path, int count, const std::function<Fetched()>& fetch,
             const std::vector<WriteLoad>& loads, pid_t server = -1) {
  const auto timed = [&](Latencies& latencies, Latencies& first) {
    for (int i = 0; i < count; ++i) {
      const auto s = Clock::now();
      const Fetched fetched = fetch();
      const std::size_t values = fetched.values;
      latencies.ms.push_back(ms(Clock::now() - s));
      first.ms.push_back(fetched.first_ms);
      if (values != kTotalSamples) {
        std::fprintf(stderr, "fetch returned %zu values\n", values);
        std::exit(1);
      }
    }
  };
  for (int i = 0; i < 3; ++i) fetch();  // warm the page caches
  const double own_before = own_cpu_ms();
  const double server_before = server > 0 ? process_cpu_ms(server) : 0.0;
  Latencies idle;
  Latencies idle_first;
  timed(idle, idle_first);
  const double own_cpu = (own_cpu_ms() - own_before) / count;
  const double server_cpu = server > 0 ? (process_cpu_ms(server) - server_before) / count : 0.0;
  const std::string cpu = server > 0 ? "CPU per fetch: client " + format_ms(own_cpu) + ", server " +
                                           format_ms(server_cpu)
                                     : "CPU per fetch " + format_ms(own_cpu);
  std::printf("| %s | idle | %.1f | %.1f | %.1f | %s%s |\n", path.c_str(), idle.percentile(0.5),
              idle.percentile(0.99), idle.percentile(1.0), cpu.c_str(),
              first_message(idle_first).c_str());
  std::fflush(stdout);
  for (const WriteLoad& load : loads) {
    std::atomic<bool> stop{false};
    std::atomic<int> writes{0};
    std::thread writer([&] {
      while (!stop) {
        load.write();
        ++writes;
      }
    });
    while (writes == 0) std::this_thread::sleep_for(1ms);  // the first write is done
    const int writes_before = writes;
    Latencies busy;
    Latencies busy_first;
    timed(busy, busy_first);
    const int writes_during = writes - writes_before;
    stop = true;
    writer.join();
    std::printf("| %s | %s | %.1f | %.1f | %.1f | %d written during the row%s |\n", path.c_str(),
                load.name.c_str(), busy.percentile(0.5), busy.percentile(0.99),
                busy.percentile(1.0), writes_during, first_message(busy_first).c_str());
    std::fflush(stdout);
  }
}

// Decompositions written by a second Store on `data_dir`'s file: each write a new pair
// batch (no runs: the server never looks at it), its group claimed, then completed with 60
// parts of 12,001 samples, as the decomposer writes a 30-channel pair's.
class DecompositionWriter {
 public:
  explicit DecompositionWriter(const std::filesystem::path& data_dir) : store_(data_dir) {
    for (const auto& c : basintwin::testing::synthetic_pair_member(0.0, 30, kTotalSamples / 30)) {
      for (const char* part : {".odd", ".even"}) {
        parts_.push_back(bs::Channel{c.name + part, c.start, c.dt, c.values});
      }
    }
  }
  void write() {
    bs::NewBatch batch;
    batch.kind = bs::BatchKind::kPair;
    batch.label = "fetch-bench decomposition";
    batch.phases_deg = {0.0, 180.0};
    const auto created = store_.create_batch(batch, {});
    if (!created || !store_.claim_decomposition(created->id, 0, {}, {0.0, 180.0})) {
      std::fprintf(stderr, "cannot claim a decomposition for the write load\n");
      std::exit(1);
    }
    store_.complete_decomposition(created->id, 0, parts_, "{}", "fetch-bench");
  }

 private:
  bs::Store store_;
  std::vector<bs::Channel> parts_;
};

bs::UploadRequest upload_request(double phase, std::optional<std::int64_t> batch) {
  bs::UploadRequest request;
  request.case_name = "fetch-bench";
  request.phase_deg = phase;
  request.batch_id = batch;
  request.new_batch_kind = bs::BatchKind::kPair;
  for (auto& c :
       basintwin::testing::synthetic_pair_member(phase, record_channels, record_samples)) {
    request.channels.push_back(bs::Channel{c.name, c.start, c.dt, std::move(c.values)});
  }
  return request;
}

void core_rows(const std::filesystem::path& dir, int count) {
  bs::testing::SineEngine engine;
  bs::testing::HalfSumAnalyzer analyzer;
  bs::ServiceOptions options;
  options.max_upload_samples = std::int64_t{1} << 26;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  bs::ServiceCore core(dir, engine, analyzer, bs::local_executor_factory(), options);
  core.start();
  const auto crest = upload_request(0.0, std::nullopt);
  auto trough = upload_request(180.0, std::nullopt);
  const auto first = core.upload_measured(crest);
  trough.batch_id = first.batch.id;
  core.upload_measured(trough);
  const std::int64_t run_id = first.run.id;
  auto single = crest;
  single.new_batch_kind = bs::BatchKind::kSingle;
  DecompositionWriter decompositions(dir);
  const std::vector<WriteLoad> loads{{"uploads", [&] { core.upload_measured(single); }},
                                     {"decompositions", [&] { decompositions.write(); }},
                                     {"pair uploads", [&] {
                                        const auto a = core.upload_measured(crest);
                                        auto b = trough;
                                        b.batch_id = a.batch.id;
                                        core.upload_measured(b);
                                      }}};
  measure(
      "core, whole", count,
      [&] {
        std::vector<std::unique_ptr<std::uint8_t[]>> buffers;
        std::size_t values = 0;
        bs::Store::ChannelBytesSink sink;
        sink.place = [&](const bs::ChannelInfo& stored) {
          const auto size = static_cast<std::size_t>(stored.sample_count) * 8;
          buffers.push_back(std::make_unique_for_overwrite<std::uint8_t[]>(size));
          return std::span<std::uint8_t>(buffers.back().get(), size);
        };
        for (const auto& info : core.read_whole_run_channels(run_id, {}, sink)) {
          values += static_cast<std::size_t>(info.sample_count);
        }
        return Fetched{values};
      },
      loads);
  measure("core, by channel", count,
          [&] {
            std::size_t values = 0;
            for (const auto& info : core.run_channels(run_id)) {
              values += core.read_run_channel(run_id, info.name).values.size();
            }
            return Fetched{values};
          },
          {});
}

void limit(grpc::ClientContext& c) { c.set_deadline(std::chrono::system_clock::now() + 120s); }

void check(const grpc::Status& s, const char* what) {
  if (!s.ok()) {
    std::fprintf(stderr, "%s failed: %s\n", what, s.error_message().c_str());
    std::exit(1);
  }
}

// An upload of the fetched record's shape, or (write_load) of the write loads' record: always
// 30 channels of 12,001 samples, whatever the fetched record's shape.
v1::UploadResponse upload30(v1::Runs::Stub& stub, double phase, std::int64_t batch,
                            v1::BatchKind kind = v1::BATCH_KIND_PAIR, bool write_load = false) {
  grpc::ClientContext context;
  limit(context);
  const auto channels = basintwin::testing::synthetic_pair_member(
      phase, write_load ? 30 : record_channels, write_load ? kTotalSamples / 30 : record_samples);
  v1::UploadMetadata metadata;
  metadata.set_case_name("fetch-bench");
  metadata.set_phase_deg(phase);
  metadata.set_batch_id(batch);
  metadata.set_new_batch_kind(kind);
  for (const auto& channel : channels) (*metadata.mutable_units())[channel.name] = "m";
  v1::UploadResponse response;
  check(basintwin::testing::upload_measured_run(stub, context, std::move(metadata), channels,
                                                response),
        "UploadMeasuredRun");
  return response;
}

// The test bed (the serve code over the sine engine) on a fresh data folder in `dir`, gRPC on
// a free loopback port, two workers, its log in dir/server.log.
basintwin::testing::ServerProcess start_test_bed(const std::filesystem::path& dir) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "data");
  return basintwin::testing::ServerProcess(
      basintwin::testing::project_binary("basintwin-server-testbed"),
      {"serve", "--data-dir", (dir / "data").string(), "--grpc-listen", "127.0.0.1:{port}",
       "--workers", "2"},
      dir / "server.log");
}

// The gRPC rows (chunk_samples 0: the server's default). `profile`: only `count` idle
// fetches, after printing the server's pid and pausing for a profiler to attach.
void grpc_rows(const std::filesystem::path& dir, int count, int chunk_samples, bool loads,
               bool profile = false) {
  basintwin::testing::ServerProcess server = start_test_bed(dir);
  const auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto stub = v1::Runs::NewStub(channel);
  const auto crest = upload30(*stub, 0, 0);
  upload30(*stub, 180, crest.batch().id());
  const std::int64_t run_id = crest.run().id();
  // One message object for every read of every fetch, as a streaming client keeps one.
  v1::SeriesChunk chunk;
  const auto fetch = [&] {
    const auto start = Clock::now();
    grpc::ClientContext context;
    limit(context);
    v1::StreamSeriesRequest request;
    request.set_run_id(run_id);
    if (chunk_samples > 0) request.mutable_selection()->set_chunk_samples(chunk_samples);
    auto reader = stub->StreamSeries(&context, request);
    Fetched fetched;
    while (reader->Read(&chunk)) {
      if (fetched.first_ms < 0.0) fetched.first_ms = ms(Clock::now() - start);
      fetched.values += static_cast<std::size_t>(chunk.values_size());
    }
    check(reader->Finish(), "StreamSeries");
    return fetched;
  };
  if (profile) {
    std::fprintf(stderr, "fetch_bench: test bed pid %d; fetching in 2 s\n",
                 static_cast<int>(server.pid()));
    std::this_thread::sleep_for(2s);
    const double before = process_cpu_ms(server.pid());
    for (int i = 0; i < count; ++i) fetch();
    std::fprintf(stderr, "fetch_bench: server CPU per fetch %.2f ms\n",
                 (process_cpu_ms(server.pid()) - before) / count);
    server.stop();
    return;
  }
  // The writers have their own channel (their own connection), as a second client would.
  auto writer_stub =
      v1::Runs::NewStub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  std::vector<WriteLoad> writes;
  std::unique_ptr<DecompositionWriter> decompositions;
  if (loads) {
    decompositions = std::make_unique<DecompositionWriter>(dir / "data");
    writes = {{"uploads", [&] { upload30(*writer_stub, 0, 0, v1::BATCH_KIND_SINGLE, true); }},
              {"decompositions", [&] { decompositions->write(); }},
              {"pair uploads", [&] {
                 const auto a = upload30(*writer_stub, 0, 0, v1::BATCH_KIND_PAIR, true);
                 upload30(*writer_stub, 180, a.batch().id(), v1::BATCH_KIND_PAIR, true);
               }}};
  }
  measure("gRPC StreamSeries" + (chunk_samples > 0 ? ", chunks of " + std::to_string(chunk_samples)
                                                   : std::string(", default chunks")),
          count, fetch, writes, server.pid());
  server.stop();
}

// `fetch_bench COUNT uploads`: the uploads' own cost, COUNT single-run uploads of the
// 30-channel record one after the other through the test bed, nothing else running: p50 /
// p99 of an upload's wall time and the server's CPU per upload (parsing, checks, checksums,
// SQLite, fsync), after printing the server's pid and pausing 2 s (attach `perf record -g -p
// PID` then).
void upload_rows(const std::filesystem::path& dir, int count) {
  basintwin::testing::ServerProcess server = start_test_bed(dir);
  auto stub =
      v1::Runs::NewStub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  for (int i = 0; i < 3; ++i) upload30(*stub, 0, 0, v1::BATCH_KIND_SINGLE, true);
  std::fprintf(stderr, "fetch_bench: test bed pid %d; uploading in 2 s\n",
               static_cast<int>(server.pid()));
  std::this_thread::sleep_for(2s);
  Latencies wall;
  const double own_before = own_cpu_ms();
  const double before = process_cpu_ms(server.pid());
  for (int i = 0; i < count; ++i) {
    const auto start = Clock::now();
    upload30(*stub, 0, 0, v1::BATCH_KIND_SINGLE, true);
    wall.ms.push_back(ms(Clock::now() - start));
  }
  const double server_cpu = (process_cpu_ms(server.pid()) - before) / count;
  const double client_cpu = (own_cpu_ms() - own_before) / count;
  std::printf(
      "| gRPC UploadMeasuredRun, 30 x 12,001 samples | %.1f | %.1f | %.1f | CPU per "
      "upload: client %.1f ms, server %.1f ms |\n",
      wall.percentile(0.5), wall.percentile(0.99), wall.percentile(1.0), client_cpu, server_cpu);
  server.stop();
}

}  // namespace

int main(int argc, char** argv) {
  // This process (the client, and the in-process core rows) keeps the memory it frees instead
  // of giving it back to the system after each fetch: otherwise gRPC's receive buffers are
  // faulted in again on every fetch or not, depending on the allocator's history (its
  // thresholds adapt), and the client's CPU per fetch varied from 1 to 5 ms between runs.
  // The server (a separate process) keeps its own allocator's defaults.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // Arguments other than a count (./scripts/dev bench passes Google Benchmark flags to every
  // bench) leave the default.
  const bool counted = argc > 1 && std::isdigit(static_cast<unsigned char>(argv[1][0])) != 0;
  const int count = counted ? std::max(10, std::atoi(argv[1])) : 200;
  if (std::getenv("BASINTWIN_BIN_DIR") == nullptr) {
    const auto bin =
        std::filesystem::read_symlink("/proc/self/exe").parent_path().parent_path() / "bin";
    ::setenv("BASINTWIN_BIN_DIR", bin.c_str(), 1);
  }
  // CHANNELS only after a count and `grpc` (other arguments are Google Benchmark flags).
  if (counted && argc > 3 && std::string(argv[2]) == "grpc") {
    const int channels = std::atoi(argv[3]);
    if (channels <= 0 || kTotalSamples % static_cast<std::size_t>(channels) != 0) {
      std::fprintf(stderr, "fetch_bench: CHANNELS = %s: must divide %zu\n", argv[3], kTotalSamples);
      return 2;
    }
    record_channels = channels;
    record_samples = kTotalSamples / static_cast<std::size_t>(channels);
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("basintwin-fetch-" + std::to_string(::getpid()));
  std::printf("fetch_bench: %u cores, %d fetches per row of a %d-channel, %zu-sample run\n\n",
              std::thread::hardware_concurrency(), count, record_channels, record_samples);
  if (argc > 2 && std::string(argv[2]) == "uploads") {
    std::printf("| path | p50 [ms] | p99 [ms] | max [ms] | notes |\n|---|---|---|---|---|\n");
    upload_rows(dir / "uploads", count);
    std::filesystem::remove_all(dir);
    return 0;
  }
  if (argc > 2 && std::string(argv[2]) == "profile") {
    grpc_rows(dir / "grpc-profile", count, 0, false, true);
    std::filesystem::remove_all(dir);
    return 0;
  }
  std::printf("| path | writes | p50 [ms] | p99 [ms] | max [ms] | notes |\n");
  std::printf("|---|---|---|---|---|---|\n");
  // `fetch_bench FETCHES grpc`: the gRPC rows only (with BASINTWIN_BIN_DIR naming another
  // build's test bed: that build's server measured with this client and these loads).
  if (argc <= 2 || std::string(argv[2]) != "grpc") core_rows(dir / "core", count);
  grpc_rows(dir / "grpc", count, 0, true);
  grpc_rows(dir / "grpc-8192", count, 8192, false);
  std::filesystem::remove_all(dir);
  return 0;
}
