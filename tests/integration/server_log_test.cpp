// The log of the real serve command (basintwin-server-testbed: the same serve code over the
// deterministic sine engine of server/core/test_doubles.hpp): one line per run state change
// (QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED) naming the run, its case, phase and batch;
// and after a kill -9, the recovery line names the runs it queued again.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;

// A loaded 2-core machine can be slow; every wait is on an event, this only bounds it.
constexpr auto kWaitLimit = 60s;

std::string sine_spec(double amplitude, const std::string& extra = "") {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":2.0,"dt":0.01)" + extra + "}";
}

class ServerLogTest : public testing::TempDirTest {
 protected:
  std::unique_ptr<testing::ServerProcess> start(const std::string& log_name) {
    auto server = std::make_unique<testing::ServerProcess>(
        testing::project_binary("basintwin-server-testbed"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:{port}", "--workers", "2", "--grace",
                                 "0.5"},
        temp_path() / log_name, kWaitLimit);
    stub_ = v1::Runs::NewStub(
        grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
    return server;
  }
  v1::Run submit(const std::string& spec) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kWaitLimit);
    v1::SubmitRunRequest request;
    request.set_spec_json(spec);
    v1::SubmitResponse response;
    const auto status = stub_->SubmitRun(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.runs_size() > 0 ? response.runs(0) : v1::Run{};
  }
  v1::Run get(std::int64_t id) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kWaitLimit);
    v1::GetRunRequest request;
    request.set_run_id(id);
    v1::Run run;
    EXPECT_TRUE(stub_->GetRun(&context, request, &run).ok());
    return run;
  }
  // Polls until the run is in `state`; false after kWaitLimit.
  bool wait_for_state(std::int64_t id, v1::RunState state) {
    const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
    while (get(id).state() != state) {
      if (std::chrono::steady_clock::now() > give_up) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }
  void cancel(std::int64_t id) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kWaitLimit);
    v1::CancelRunRequest request;
    request.set_run_id(id);
    v1::Run run;
    const auto status = stub_->CancelRun(&context, request, &run);
    EXPECT_TRUE(status.ok()) << status.error_message();
  }

  std::unique_ptr<v1::Runs::Stub> stub_;
};

// "run 3 (F11, phase 0, batch 3) " + what follows.
std::string line_of(const v1::Run& run, const std::string& rest) {
  return "core: run " + std::to_string(run.id()) + " (F11, phase 0, batch " +
         std::to_string(run.batch_id()) + ") " + rest;
}

TEST_F(ServerLogTest, EveryRunStateChangeIsOneLineNamingTheRunAndItsCase) {
  auto server = start("server.log");
  const v1::Run ok = submit(sine_spec(0.01));
  const v1::Run failing = submit(sine_spec(0.02, R"(,"fail":"the wave maker tripped")"));
  const v1::Run blocked = submit(sine_spec(0.03, R"(,"block":true)"));
  ASSERT_TRUE(wait_for_state(ok.id(), v1::RUN_STATE_SUCCEEDED));
  ASSERT_TRUE(wait_for_state(failing.id(), v1::RUN_STATE_FAILED));
  ASSERT_TRUE(wait_for_state(blocked.id(), v1::RUN_STATE_RUNNING));
  cancel(blocked.id());
  ASSERT_TRUE(wait_for_state(blocked.id(), v1::RUN_STATE_CANCELLED));
  // The same spec again is answered from the stored result.
  const v1::Run reused = submit(sine_spec(0.01));

  for (const auto& wanted :
       {line_of(ok, "QUEUED\n"), line_of(ok, "RUNNING\n"), line_of(ok, "SUCCEEDED in "),
        line_of(failing, "QUEUED\n"), line_of(failing, "RUNNING\n"),
        line_of(failing, "FAILED: the wave maker tripped\n"), line_of(blocked, "QUEUED\n"),
        line_of(blocked, "RUNNING\n"), line_of(blocked, "CANCELLED\n"),
        line_of(reused, "SUCCEEDED: the result of run " + std::to_string(ok.id()) + " reused\n")}) {
    EXPECT_TRUE(server->wait_for_log(wanted, kWaitLimit)) << "missing: " << wanted << "\n"
                                                          << server->log();
  }
  // Once each: a progress update logs nothing, and the executor does not repeat the failure.
  EXPECT_EQ(server->stop(), 0) << server->log();
  const std::string log = server->log();
  for (const auto& once : {line_of(ok, "RUNNING\n"), line_of(failing, "FAILED")}) {
    EXPECT_EQ(log.find(once), log.rfind(once)) << once << "\n" << log;
  }
  EXPECT_EQ(log.find("the wave maker tripped"), log.rfind("the wave maker tripped")) << log;
}

TEST_F(ServerLogTest, AfterAKillTheRecoveryLineNamesTheInterruptedRuns) {
  auto server = start("first.log");
  const v1::Run first = submit(sine_spec(0.01, R"(,"block":true)"));
  const v1::Run second = submit(sine_spec(0.02, R"(,"block":true)"));
  ASSERT_TRUE(wait_for_state(first.id(), v1::RUN_STATE_RUNNING));
  ASSERT_TRUE(wait_for_state(second.id(), v1::RUN_STATE_RUNNING));
  server->kill_now();
  server = start("second.log");
  const std::string wanted =
      "executor: 2 run(s) interrupted by the last shutdown or crash "
      "queued again: run " +
      std::to_string(first.id()) + " (F11, phase 0), run " + std::to_string(second.id()) +
      " (F11, phase 0)\n";
  EXPECT_TRUE(server->wait_for_log(wanted, kWaitLimit)) << "missing: " << wanted << "\n"
                                                        << server->log();
  for (const auto& run : {first, second}) {
    // Started again: its second attempt.
    EXPECT_TRUE(server->wait_for_log(line_of(run, "RUNNING, attempt 2\n"), kWaitLimit))
        << server->log();
    cancel(run.id());
    EXPECT_TRUE(server->wait_for_log(line_of(run, "CANCELLED\n"), kWaitLimit)) << server->log();
  }
  EXPECT_EQ(server->stop(), 0) << server->log();
}

}  // namespace
}  // namespace basintwin
