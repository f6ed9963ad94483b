// Server load figures (issue 9) on loopback: the server test bed (the real serve code over the
// deterministic sine engine, so that the engine's cost does not hide the server's) as a child
// process, driven over gRPC by client threads in this process.
//   1. submission throughput and latency: 1,000 single runs from 4 client threads;
//   2. the server's resident memory before and after those 1,000 runs;
//   3. unary GetRun and ListRuns throughput and latency percentiles with 1, 4 and 16 clients;
//   4. 100 concurrent WatchRun streams on one run: all see its final state, and how long after
//      the first watcher the last one does;
//   5. fetching a stored 60 s, 200 Hz, 30-channel run (an upload) over StreamSeries, and the
//      decomposition of a 30-channel uploaded pair (GetDecomposition + StreamDecomposition).
// Not a Google Benchmark: it prints a markdown table for bench/RESULTS.md. Run it with
// ./scripts/dev bench or build/bench/server_load_bench (it finds build/bin/ itself).
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/grpc_upload.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"

namespace v1 = basintwin::v1;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

std::unique_ptr<v1::Runs::Stub> connect(const std::string& address) {
  return v1::Runs::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

void limit(grpc::ClientContext& c) { c.set_deadline(std::chrono::system_clock::now() + 60s); }

void check(const grpc::Status& s, const char* what) {
  if (!s.ok()) {
    std::fprintf(stderr, "%s failed: %s\n", what, s.error_message().c_str());
    std::exit(1);
  }
}

double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Latencies {
  std::vector<double> ms;
  double percentile(double p) {
    std::sort(ms.begin(), ms.end());
    if (ms.empty()) return 0.0;
    return ms[std::min(ms.size() - 1,
                       static_cast<std::size_t>(p * static_cast<double>(ms.size())))];
  }
};

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

std::string sine_spec(int k, int sleep_us = 0) {
  return R"({"name":"load","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(0.01 + 1e-5 * k) +
         R"(,"tp":1.0},"duration":2.0,"dt":0.01,"step_sleep_us":)" + std::to_string(sleep_us) + "}";
}

v1::Run watch_to_end(v1::Runs::Stub& stub, std::int64_t id) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 300s);
  v1::WatchRunRequest request;
  request.set_run_id(id);
  auto reader = stub.WatchRun(&context, request);
  v1::Run run, last;
  while (reader->Read(&run)) last = run;
  check(reader->Finish(), "WatchRun");
  return last;
}

// Uploads a 30-channel record of n samples at 200 Hz; returns the response.
v1::UploadResponse upload30(v1::Runs::Stub& stub, double phase, std::int64_t batch, std::size_t n) {
  grpc::ClientContext context;
  limit(context);
  const auto channels = basintwin::testing::synthetic_pair_member(phase, 30, n);
  v1::UploadMetadata metadata;
  metadata.set_case_name("load-upload");
  metadata.set_phase_deg(phase);
  metadata.set_batch_id(batch);
  metadata.set_new_batch_kind(v1::BATCH_KIND_PAIR);
  for (const auto& channel : channels) (*metadata.mutable_units())[channel.name] = "m";
  v1::UploadResponse response;
  check(basintwin::testing::upload_measured_run(stub, context, std::move(metadata), channels,
                                                response),
        "UploadMeasuredRun");
  return response;
}

}  // namespace

int main() {
  // The test bed sits in build/bin beside this program's build/bench.
  if (std::getenv("BASINTWIN_BIN_DIR") == nullptr) {
    const auto bin =
        std::filesystem::read_symlink("/proc/self/exe").parent_path().parent_path() / "bin";
    ::setenv("BASINTWIN_BIN_DIR", bin.c_str(), 1);
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("basintwin-load-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "data");
  basintwin::testing::ServerProcess server(
      basintwin::testing::project_binary("basintwin-server-testbed"),
      {"serve", "--data-dir", (dir / "data").string(), "--grpc-listen", "127.0.0.1:{port}",
       "--workers", "2", "--max-queued-runs", "5000"},
      dir / "server.log");
  const std::string address = server.address();
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("server_load_bench: %u cores, server test bed pid %d on %s\n\n", cores,
              static_cast<int>(server.pid()), address.c_str());
  std::printf("| measure | figure |\n|---|---|\n");
  const long rss_start = rss_kib(server.pid());

  // 1. Submissions.
  {
    constexpr int kRuns = 1000, kClients = 4;
    std::vector<std::int64_t> ids(kRuns);
    std::vector<Latencies> lat(kClients);
    const auto t0 = Clock::now();
    std::vector<std::thread> threads;
    for (int c = 0; c < kClients; ++c) {
      threads.emplace_back([&, c] {
        auto stub = connect(address);
        for (int k = c; k < kRuns; k += kClients) {
          grpc::ClientContext context;
          limit(context);
          v1::SubmitRunRequest request;
          request.set_spec_json(sine_spec(k));
          v1::SubmitResponse response;
          const auto s = Clock::now();
          check(stub->SubmitRun(&context, request, &response), "SubmitRun");
          lat[c].ms.push_back(ms(Clock::now() - s));
          ids[k] = response.runs(0).id();
        }
      });
    }
    for (auto& t : threads) t.join();
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    Latencies all;
    for (auto& l : lat) all.ms.insert(all.ms.end(), l.ms.begin(), l.ms.end());
    std::printf(
        "| SubmitRun, %d runs from %d clients (each a durable commit) | %.0f /s; p50 %.1f ms, p99 "
        "%.1f ms |\n",
        kRuns, kClients, kRuns / seconds, all.percentile(0.5), all.percentile(0.99));
    auto stub = connect(address);
    const auto t1 = Clock::now();
    for (const auto id : ids) {
      if (watch_to_end(*stub, id).state() != v1::RUN_STATE_SUCCEEDED) {
        std::fprintf(stderr, "run %lld did not succeed\n", static_cast<long long>(id));
        return 1;
      }
    }
    std::printf(
        "| 1,000 sine runs (201 samples each) through 2 workers, after submission | %.1f s |\n",
        std::chrono::duration<double>(Clock::now() - t1).count());
    std::printf("| server resident memory: at start / after 1,000 runs | %.1f MiB / %.1f MiB |\n",
                rss_start / 1024.0, rss_kib(server.pid()) / 1024.0);
  }

  // 3. Unary calls.
  for (const char* call : {"GetRun", "ListRuns"}) {
    for (int clients : {1, 4, 16}) {
      std::vector<Latencies> lat(clients);
      std::atomic<bool> stop{false};
      std::vector<std::thread> threads;
      const auto t0 = Clock::now();
      for (int c = 0; c < clients; ++c) {
        threads.emplace_back([&, c] {
          auto stub = connect(address);
          int k = c;
          while (!stop) {
            grpc::ClientContext context;
            limit(context);
            const auto s = Clock::now();
            if (call[0] == 'G') {
              v1::GetRunRequest request;
              request.set_run_id(1 + (k++ % 1000));
              v1::Run run;
              check(stub->GetRun(&context, request, &run), "GetRun");
            } else {
              v1::ListRunsRequest request;
              request.set_page_size(50);
              v1::ListRunsResponse response;
              check(stub->ListRuns(&context, request, &response), "ListRuns");
            }
            lat[c].ms.push_back(ms(Clock::now() - s));
          }
        });
      }
      std::this_thread::sleep_for(3s);
      stop = true;
      for (auto& t : threads) t.join();
      const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      Latencies all;
      for (auto& l : lat) all.ms.insert(all.ms.end(), l.ms.begin(), l.ms.end());
      std::printf(
          "| %s%s, %d client thread%s | %.0f calls/s; p50 %.2f ms, p90 %.2f ms, p99 %.2f ms |\n",
          call, call[0] == 'L' ? " (page of 50)" : "", clients, clients > 1 ? "s" : "",
          all.ms.size() / seconds, all.percentile(0.5), all.percentile(0.9), all.percentile(0.99));
    }
  }

  // 4. Watchers.
  {
    auto stub = connect(address);
    grpc::ClientContext context;
    limit(context);
    v1::SubmitRunRequest request;
    request.set_spec_json(sine_spec(5000, 10000));  // 201 steps of 10 ms: 2 s of wall time
    request.set_fresh(true);
    v1::SubmitResponse response;
    check(stub->SubmitRun(&context, request, &response), "SubmitRun");
    const auto id = response.runs(0).id();
    std::mutex m;
    std::vector<Clock::time_point> seen;
    std::atomic<int> succeeded{0};
    std::vector<std::thread> threads;
    for (int w = 0; w < 100; ++w) {
      threads.emplace_back([&] {
        auto own = connect(address);
        const auto last = watch_to_end(*own, id);
        const auto at = Clock::now();
        if (last.state() == v1::RUN_STATE_SUCCEEDED) ++succeeded;
        const std::lock_guard lock(m);
        seen.push_back(at);
      });
    }
    for (auto& t : threads) t.join();
    std::sort(seen.begin(), seen.end());
    std::printf(
        "| 100 WatchRun streams on one 2 s run: final state seen by | %d of 100; last %.1f ms "
        "after first |\n",
        succeeded.load(), ms(seen.back() - seen.front()));
  }

  // 5. Stored 30-channel records.
  {
    auto stub = connect(address);
    const std::size_t n = 12001;
    const auto crest = upload30(*stub, 0, 0, n);
    const auto trough = upload30(*stub, 180, crest.batch().id(), n);
    // The pair decomposes on its own once both uploads are in; measure after that, so that
    // these figures are of an idle server (reads no longer wait for writes since the store's
    // read pool; fetch_bench measures fetches during writes).
    {
      grpc::ClientContext wc;
      wc.set_deadline(std::chrono::system_clock::now() + 120s);
      v1::WatchBatchRequest wr;
      wr.set_batch_id(crest.batch().id());
      auto reader = stub->WatchBatch(&wc, wr);
      v1::Batch b;
      while (reader->Read(&b)) {
      }
      check(reader->Finish(), "WatchBatch");
    }
    Latencies fetch;
    for (int rep = 0; rep < 20; ++rep) {
      grpc::ClientContext context;
      limit(context);
      v1::StreamSeriesRequest request;
      request.set_run_id(crest.run().id());
      const auto s = Clock::now();
      auto reader = stub->StreamSeries(&context, request);
      v1::SeriesChunk chunk;
      std::size_t values = 0;
      while (reader->Read(&chunk)) values += chunk.values_size();
      check(reader->Finish(), "StreamSeries");
      fetch.ms.push_back(ms(Clock::now() - s));
      if (values != 30 * n) {
        std::fprintf(stderr, "StreamSeries returned %zu values\n", values);
        return 1;
      }
    }
    std::printf(
        "| StreamSeries of a stored 60 s, 200 Hz, 30-channel run (2.9 MB), 20 times | p50 %.1f ms, "
        "max %.1f ms |\n",
        fetch.percentile(0.5), fetch.percentile(1.0));
    Latencies dec;
    int parts_count = 0;
    for (int rep = 0; rep < 10; ++rep) {
      const auto s = Clock::now();
      grpc::ClientContext c1;
      limit(c1);
      v1::GetDecompositionRequest gr;
      gr.set_batch_id(crest.batch().id());
      v1::Decomposition d;
      check(stub->GetDecomposition(&c1, gr, &d), "GetDecomposition");
      grpc::ClientContext c2;
      limit(c2);
      v1::StreamDecompositionRequest sr;
      sr.set_batch_id(crest.batch().id());
      auto parts = stub->StreamDecomposition(&c2, sr);
      v1::SeriesChunk chunk;
      std::size_t values = 0;
      while (parts->Read(&chunk)) values += chunk.values_size();
      check(parts->Finish(), "StreamDecomposition");
      dec.ms.push_back(ms(Clock::now() - s));
      if (values % n != 0 || values != static_cast<std::size_t>(d.parts_size()) * n) {
        std::fprintf(stderr, "StreamDecomposition returned %zu values for %d parts\n", values,
                     d.parts_size());
        return 1;
      }
      parts_count = d.parts_size();
    }
    std::printf(
        "| GetDecomposition + StreamDecomposition of that pair (%d parts, %.1f MB), 10 times | p50 "
        "%.1f ms, max %.1f ms |\n",
        parts_count, parts_count * n * 8 / 1e6, dec.percentile(0.5), dec.percentile(1.0));
  }
  server.stop();
  std::filesystem::remove_all(dir);
  return 0;
}
