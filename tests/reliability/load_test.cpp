// Load (issue 9): a bounded burst from several client processes on loopback against the server
// test bed with a small queue (--max-queued-runs 40, one slow worker). Four submitter
// processes send 60 runs each as fast as they can while two reader processes list and get
// runs. Checks: every acknowledged submission is stored and ends SUCCEEDED; every refusal is
// RESOURCE_EXHAUSTED and names the limit; some were refused (the limit was reached);
// readers never saw an error. Recovery: after the burst the test fills the queue until a
// submission is refused, waits for the oldest QUEUED run to leave the queue, and the next
// submission is accepted (and stored, and ends SUCCEEDED like the others). How many burst
// submissions were accepted after their own process saw a refusal depends on timing and is
// only printed, with the latency percentiles. The client processes are this test binary re-run with
// BASINTWIN_LOAD_ROLE set (see main below).
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;
using Clock = std::chrono::steady_clock;

constexpr int kSubmitters = 4, kReaders = 2, kRunsPerSubmitter = 60, kQueueLimit = 40;

std::unique_ptr<v1::Runs::Stub> connect(const std::string& address) {
  return v1::Runs::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

double since_ms(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// Client roles. Output, one line each: "ok ID MS", "refused CODE MS MESSAGE", "read MS",
// "error CODE MESSAGE".
// One fresh run of the sine engine, 201 steps of 0.1 ms (about 20 ms on the one worker).
grpc::Status submit_one(v1::Runs::Stub& stub, int n, v1::SubmitResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 30s);
  v1::SubmitRunRequest request;
  request.set_spec_json(R"({"name":"load","wave":{"type":"focused","focus_amplitude":)" +
                        std::to_string(0.01 + 1e-4 * n) +
                        R"(,"tp":1.0},"duration":2.0,"dt":0.01,"step_sleep_us":100})");
  request.set_fresh(true);
  return stub.SubmitRun(&context, request, response);
}

int submitter(const std::string& address, int index) {
  auto stub = connect(address);
  for (int k = 0; k < kRunsPerSubmitter; ++k) {
    v1::SubmitResponse response;
    const auto t = Clock::now();
    const auto status = submit_one(*stub, index * kRunsPerSubmitter + k, &response);
    if (status.ok()) {
      std::cout << "ok " << response.runs(0).id() << " " << since_ms(t) << "\n";
    } else {
      std::cout << "refused " << status.error_code() << " " << since_ms(t) << " "
                << status.error_message() << "\n";
    }
  }
  return 0;
}

int reader(const std::string& address, double seconds) {
  auto stub = connect(address);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  for (int k = 0; Clock::now() < end; ++k) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 30s);
    const auto t = Clock::now();
    grpc::Status status;
    if (k % 2 == 0) {
      v1::ListRunsRequest request;
      request.set_page_size(20);
      v1::ListRunsResponse response;
      status = stub->ListRuns(&context, request, &response);
    } else {
      v1::GetRunRequest request;
      request.set_run_id(1 + k % 50);
      v1::Run run;
      status = stub->GetRun(&context, request, &run);
      if (status.error_code() == grpc::StatusCode::NOT_FOUND) status = grpc::Status::OK;
    }
    if (status.ok()) {
      std::cout << "read " << since_ms(t) << "\n";
    } else {
      std::cout << "error " << status.error_code() << " " << status.error_message() << "\n";
    }
  }
  return 0;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
}

class Load : public testing::TempDirTest {};

TEST_F(Load, ABurstFromSeveralProcessesLosesNothingAndMeetsTheQueueLimit) {
  std::filesystem::create_directories(temp_path() / "data");
  testing::ServerProcess server(
      testing::project_binary("basintwin-server-testbed"),
      {"serve", "--data-dir", (temp_path() / "data").string(), "--grpc-listen", "127.0.0.1:{port}",
       "--workers", "1", "--max-queued-runs", std::to_string(kQueueLimit)},
      temp_path() / "server.log");
  const auto self = std::filesystem::read_symlink("/proc/self/exe");
  std::vector<std::thread> clients;
  std::vector<testing::ProcessResult> results(kSubmitters + kReaders);
  for (int i = 0; i < kSubmitters + kReaders; ++i) {
    clients.emplace_back([&, i] {
      const std::string role = i < kSubmitters ? "submit" : "read";
      results[i] = testing::run_process(
          "/usr/bin/env",
          {"BASINTWIN_LOAD_ROLE=" + role, "BASINTWIN_LOAD_SERVER=" + server.address(),
           "BASINTWIN_LOAD_INDEX=" + std::to_string(i), self.string()});
    });
  }
  for (auto& t : clients) t.join();

  std::vector<std::int64_t> acknowledged;
  std::vector<double> submit_ms, refuse_ms, read_ms;
  int refused = 0, accepted_after_refusal = 0, read_errors = 0;
  for (int i = 0; i < kSubmitters + kReaders; ++i) {
    ASSERT_EQ(results[i].exit_code, 0) << results[i].err;
    std::istringstream lines(results[i].out);
    std::string line;
    bool seen_refusal = false;
    while (std::getline(lines, line)) {
      std::istringstream f(line);
      std::string kind;
      f >> kind;
      if (kind == "ok") {
        std::int64_t id;
        double ms;
        f >> id >> ms;
        acknowledged.push_back(id);
        submit_ms.push_back(ms);
        if (seen_refusal) ++accepted_after_refusal;
      } else if (kind == "refused") {
        int code;
        double ms;
        f >> code >> ms;
        std::string message;
        std::getline(f, message);
        EXPECT_EQ(code, static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED)) << message;
        EXPECT_NE(message.find("max_queued_runs"), std::string::npos) << message;
        refuse_ms.push_back(ms);
        ++refused;
        seen_refusal = true;
      } else if (kind == "read") {
        double ms;
        f >> ms;
        read_ms.push_back(ms);
      } else {
        ++read_errors;
        ADD_FAILURE() << "client " << i << ": " << line;
      }
    }
  }
  EXPECT_EQ(acknowledged.size() + refused,
            static_cast<std::size_t>(kSubmitters * kRunsPerSubmitter));
  EXPECT_GT(refused, 0) << "the queue limit was never reached";
  EXPECT_GE(acknowledged.size(), static_cast<std::size_t>(kQueueLimit));
  EXPECT_GT(read_ms.size(), 10u);
  EXPECT_EQ(read_errors, 0);

  auto stub = connect(server.address());
  {
    // Recovery, deterministically: fill the queue until refused (the one worker drains more
    // slowly than one client submits), then wait until the oldest QUEUED run has left the
    // queue: there is room again, nobody else submits, so the next submission is accepted.
    int n = kSubmitters * kRunsPerSubmitter;
    grpc::Status status;
    for (int tries = 0; tries < 1000; ++tries) {
      v1::SubmitResponse response;
      status = submit_one(*stub, n++, &response);
      if (!status.ok()) break;
      acknowledged.push_back(response.runs(0).id());
    }
    ASSERT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
    EXPECT_NE(status.error_message().find("max_queued_runs"), std::string::npos);
    std::int64_t oldest_queued = 0;
    {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + 30s);
      v1::ListRunsRequest request;
      request.set_page_size(1000);
      v1::ListRunsResponse response;
      ASSERT_TRUE(stub->ListRuns(&context, request, &response).ok());
      for (const auto& run : response.runs()) {
        if (run.state() == v1::RUN_STATE_QUEUED &&
            (oldest_queued == 0 || run.id() < oldest_queued)) {
          oldest_queued = run.id();
        }
      }
    }
    if (oldest_queued != 0) {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + 120s);
      v1::WatchRunRequest request;
      request.set_run_id(oldest_queued);
      auto reader = stub->WatchRun(&context, request);
      v1::Run run;
      bool left_queue = false;
      while (!left_queue && reader->Read(&run)) left_queue = run.state() != v1::RUN_STATE_QUEUED;
      context.TryCancel();
      reader->Finish();
      ASSERT_TRUE(left_queue) << "run " << oldest_queued << " never left the queue";
    }
    v1::SubmitResponse response;
    status = submit_one(*stub, n++, &response);
    ASSERT_TRUE(status.ok()) << "no recovery after the refusal: " << status.error_message();
    acknowledged.push_back(response.runs(0).id());
  }
  std::sort(acknowledged.begin(), acknowledged.end());
  EXPECT_EQ(std::adjacent_find(acknowledged.begin(), acknowledged.end()), acknowledged.end());
  for (const auto id : acknowledged) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 120s);
    v1::WatchRunRequest request;
    request.set_run_id(id);
    auto reader = stub->WatchRun(&context, request);
    v1::Run run, last;
    while (reader->Read(&run)) last = run;
    ASSERT_TRUE(reader->Finish().ok()) << "run " << id;
    EXPECT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << "run " << id;
  }
  {
    // Nothing unacknowledged slipped in: the stored runs are exactly the acknowledged ones.
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 30s);
    v1::ListRunsRequest request;
    request.set_page_size(1000);
    v1::ListRunsResponse response;
    ASSERT_TRUE(stub->ListRuns(&context, request, &response).ok());
    EXPECT_EQ(static_cast<std::size_t>(response.runs_size()), acknowledged.size());
  }
  std::cout << "load: " << acknowledged.size() << " accepted (" << accepted_after_refusal
            << " in the burst after a refusal), " << refused
            << " refused at the queue limit; submit p50 " << percentile(submit_ms, 0.5)
            << " ms p99 " << percentile(submit_ms, 0.99) << " ms; refusal p50 "
            << percentile(refuse_ms, 0.5) << " ms; " << read_ms.size() << " reads p50 "
            << percentile(read_ms, 0.5) << " ms p99 " << percentile(read_ms, 0.99) << " ms\n";
  EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace basintwin

int main(int argc, char** argv) {
  if (const char* role = std::getenv("BASINTWIN_LOAD_ROLE")) {
    const std::string address = std::getenv("BASINTWIN_LOAD_SERVER");
    const int index = std::atoi(std::getenv("BASINTWIN_LOAD_INDEX"));
    return std::string(role) == "submit" ? basintwin::submitter(address, index)
                                         : basintwin::reader(address, 3.0);
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
