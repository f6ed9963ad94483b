// The cost of the worker protocol (issue 11) on loopback: N queued runs of the server test
// bed's sine engine (a zero-cost engine producing one 60 s, 200 Hz channel, so that what is
// measured is the server, SQLite and gRPC, not physics), drained
//   1. by the local executor (--executor local, 1 and 2 threads), and
//   2. by 1 and 2 `worker --pull` processes against --executor workers,
// each timed from the moment the runs are all QUEUED (submitted to a server with no one to
// run them, which is then restarted with the backend under test) to the last SUCCEEDED.
// Not a Google Benchmark: it prints a markdown table for bench/RESULTS.md. Run it with
// ./scripts/dev bench or build/bench/workers_bench (it finds build/bin/ itself).
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/workers/worker_fixture.hpp"

namespace bt = basintwin::testing;
namespace v1 = basintwin::v1;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

constexpr int kRuns = 60;
const char* const kSpec =
    R"({"dt":0.005,"duration":60,"name":"sine","wave":{"focus_amplitude":0.05,"tp":1.0}})";

std::unique_ptr<v1::Runs::Stub> connect(const std::string& address) {
  return v1::Runs::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

std::int64_t count_succeeded(v1::Runs::Stub& runs) {
  v1::ListRunsRequest request;
  request.set_state(v1::RUN_STATE_SUCCEEDED);
  request.set_page_size(1000);
  v1::ListRunsResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 30s);
  if (!runs.ListRuns(&context, request, &response).ok()) return -1;
  return response.runs_size();
}

// Seconds from the restart of a data directory holding kRuns QUEUED runs with `serve_args`
// until all of them SUCCEEDED, with `workers` pull workers started at once.
double drain(const std::filesystem::path& dir, const std::vector<std::string>& serve_args,
             int workers) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto testbed = bt::project_binary("basintwin-server-testbed");
  const std::vector<std::string> base{"serve", "--data-dir", (dir / "data").string(),
                                      "--grpc-listen", "127.0.0.1:{port}"};
  {
    auto args = base;
    args.insert(args.end(), {"--executor", "workers"});
    bt::ServerProcess filler(testbed, args, dir / "filler.log");
    auto runs = connect(filler.address());
    for (int i = 0; i < kRuns; ++i) {
      v1::SubmitRunRequest request;
      request.set_spec_json(kSpec);
      request.set_fresh(true);
      v1::SubmitResponse response;
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + 30s);
      if (!runs->SubmitRun(&context, request, &response).ok()) std::exit(1);
    }
    filler.stop();
  }
  auto args = base;
  args.insert(args.end(), serve_args.begin(), serve_args.end());
  const auto started = Clock::now();
  bt::ServerProcess server(testbed, args, dir / "server.log");
  std::vector<std::unique_ptr<bt::WorkerProcess>> pulled;
  for (int w = 0; w < workers; ++w) {
    pulled.push_back(std::make_unique<bt::WorkerProcess>(
        testbed,
        std::vector<std::string>{"worker", "--server", server.address(), "--pull", "--poll-s",
                                 "0.05"},
        dir / ("worker" + std::to_string(w) + ".log")));
  }
  auto runs = connect(server.address());
  while (count_succeeded(*runs) < kRuns) {
    if (Clock::now() - started > 300s) std::exit(1);
    std::this_thread::sleep_for(5ms);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
  for (auto& worker : pulled) worker->signal(SIGTERM);
  for (auto& worker : pulled) worker->wait_for(10s);
  return seconds;
}

}  // namespace

int main() {
  if (std::getenv("BASINTWIN_BIN_DIR") == nullptr) {
    const auto bin =
        std::filesystem::read_symlink("/proc/self/exe").parent_path().parent_path() / "bin";
    ::setenv("BASINTWIN_BIN_DIR", bin.c_str(), 1);
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("basintwin-workers-" + std::to_string(::getpid()));
  std::printf("workers_bench: %u cores, %d queued sine runs (one 12001-sample channel each)\n\n",
              std::thread::hardware_concurrency(), kRuns);
  std::printf("| backend | drain time (from server start) | per run |\n|---|---|---|\n");
  struct Case {
    const char* name;
    std::vector<std::string> serve_args;
    int workers;
  };
  const std::vector<Case> cases{
      {"local, 1 thread", {"--executor", "local", "--workers", "1"}, 0},
      {"local, 2 threads", {"--executor", "local", "--workers", "2"}, 0},
      {"workers, 1 `worker --pull`", {"--executor", "workers"}, 1},
      {"workers, 2 `worker --pull`", {"--executor", "workers"}, 2},
  };
  for (const auto& c : cases) {
    const double seconds = drain(dir / "case", c.serve_args, c.workers);
    std::printf("| %s | %.2f s | %.1f ms |\n", c.name, seconds, 1000.0 * seconds / kRuns);
    std::fflush(stdout);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
