// Admission and cancellation of large runs (issue 22, item 2) against the shipped
// basintwin-server (real engine) over gRPC and HTTP:
//  - a valid spec over the budget (the 2000 s at 2000 Hz) is refused before it is
//    queued, naming the field to change and the serve option, on both transports;
//  - a large but admitted run cancelled during its setup (the wave field's pair sums) frees
//    its worker within the bound: with one worker, the next run starts within
//    kCancelBound of the cancel. The issue saw 30 s; the target is 1 s, the bound is generous
//    for a loaded 2-core machine (the typical figure is in docs/server.md, "Admission").
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <boost/beast/http/verb.hpp>
#include <chrono>
#include <thread>

#include "basintwin/v1/catalog.grpc.pb.h"
#include "basintwin/v1/runs.grpc.pb.h"
#include "tests/testing/http_client.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace bt = basintwin::testing;
namespace v1 = basintwin::v1;
using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kCancelBound = 5s;
constexpr auto kWaitLimit = 120s;

// A POST of JSON to the HTTP gateway.
bt::HttpReply post(int port, const std::string& target, const std::string& body) {
  return bt::http_request(port, boost::beast::http::verb::post, target, body);
}

class Admission : public bt::TempDirTest {
 protected:
  void SetUp() override {
    grpc_port_ = bt::free_loopback_port();
    server_ = std::make_unique<bt::ServerProcess>(
        bt::project_binary("basintwin-server"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:" + std::to_string(grpc_port_),
                                 "--http-listen", "127.0.0.1:{port}", "--workers", "1", "--grace",
                                 "0.5"},
        temp_path() / "server.log");
    auto channel = grpc::CreateChannel("127.0.0.1:" + std::to_string(grpc_port_),
                                       grpc::InsecureChannelCredentials());
    runs_ = v1::Runs::NewStub(channel);
    catalog_ = v1::CaseCatalog::NewStub(channel);
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "server log:\n" << server_->log();
    server_->stop();
  }
  static std::unique_ptr<grpc::ClientContext> context() {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + kWaitLimit);
    return c;
  }
  json explicit_spec(const std::string& name) {
    v1::GetCaseRequest request;
    request.set_name(name);
    v1::GetCaseResponse response;
    const auto status = catalog_->GetCase(context().get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return json::parse(response.explicit_spec_json());
  }
  grpc::Status submit(const json& spec, v1::SubmitResponse* response) {
    v1::SubmitRunRequest request;
    request.set_spec_json(spec.dump());
    request.set_fresh(true);
    return runs_->SubmitRun(context().get(), request, response);
  }
  v1::Run get(std::int64_t id) {
    v1::GetRunRequest request;
    request.set_run_id(id);
    v1::Run run;
    EXPECT_TRUE(runs_->GetRun(context().get(), request, &run).ok());
    return run;
  }

  int grpc_port_ = 0;
  std::unique_ptr<bt::ServerProcess> server_;
  std::unique_ptr<v1::Runs::Stub> runs_;
  std::unique_ptr<v1::CaseCatalog::Stub> catalog_;
};

TEST_F(Admission, ARunOverTheBudgetIsRefusedNamingTheFieldOverGrpcAndHttp) {
  // The run: valid by the schema (duration <= 3600 s, rate <= 2000 Hz), 4,000,001
  // samples in each of F14's channels.
  json spec = explicit_spec("F14");
  spec["name"] = "F14-huge";
  spec["duration"] = 2000;
  spec["output_rate_hz"] = 2000;
  spec["wave"]["focus_time"] = 1000;
  v1::SubmitResponse response;
  const auto status = submit(spec, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  const std::string message = status.error_message();
  EXPECT_NE(message.find("output_rate_hz"), std::string::npos) << message;
  EXPECT_NE(message.find("duration"), std::string::npos) << message;
  EXPECT_NE(message.find("--max-run-samples"), std::string::npos) << message;
  EXPECT_NE(message.find("4000001 samples"), std::string::npos) << message;

  const bt::HttpReply reply =
      post(server_->port(), "/api/v1/runs", json{{"specJson", spec.dump()}}.dump());
  EXPECT_EQ(reply.status, 400) << reply.body;
  const json body = json::parse(reply.body);
  EXPECT_EQ(body["field"], "output_rate_hz") << reply.body;
  EXPECT_NE(reply.body.find("--max-run-samples"), std::string::npos) << reply.body;

  // Nothing was queued.
  v1::ListRunsRequest list;
  v1::ListRunsResponse listed;
  ASSERT_TRUE(runs_->ListRuns(context().get(), list, &listed).ok());
  EXPECT_EQ(listed.runs_size(), 0);
}

TEST_F(Admission, ARunCancelledDuringItsSetupFreesItsWorkerWithinTheBound) {
  // F14s at 180 s: 322 frequencies x 15 directions = 4830 components, whose pair sums at the
  // floater's strips take the wave field's setup well past the bound (progress stays 0 %).
  json big = explicit_spec("F14s");
  big["name"] = "F14s-180s";
  big["duration"] = 180;
  v1::SubmitResponse submitted;
  ASSERT_TRUE(submit(big, &submitted).ok());
  const std::int64_t big_id = submitted.runs(0).id();
  const auto give_up = Clock::now() + kWaitLimit;
  while (get(big_id).state() != v1::RUN_STATE_RUNNING && Clock::now() < give_up) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_EQ(get(big_id).state(), v1::RUN_STATE_RUNNING);
  std::this_thread::sleep_for(1s);  // into the setup
  EXPECT_EQ(get(big_id).progress(), 0.0)
      << "not in the setup any more: the test needs a larger run";

  // A small wave-only run waits for the one worker.
  json small = explicit_spec("F11");
  small["name"] = "F11-short";
  small.erase("floater");
  small["duration"] = 4;
  small["wave"]["focus_time"] = 2;
  v1::SubmitResponse queued;
  ASSERT_TRUE(submit(small, &queued).ok());
  const std::int64_t small_id = queued.runs(0).id();
  EXPECT_EQ(get(small_id).state(), v1::RUN_STATE_QUEUED);

  v1::CancelRunRequest cancel;
  cancel.set_run_id(big_id);
  v1::Run cancelled;
  const auto cancelled_at = Clock::now();
  ASSERT_TRUE(runs_->CancelRun(context().get(), cancel, &cancelled).ok());
  EXPECT_EQ(cancelled.state(), v1::RUN_STATE_CANCELLED);
  while (get(small_id).state() == v1::RUN_STATE_QUEUED && Clock::now() < give_up) {
    std::this_thread::sleep_for(10ms);
  }
  const auto freed_after = Clock::now() - cancelled_at;
  std::cout << "worker freed "
            << std::chrono::duration_cast<std::chrono::milliseconds>(freed_after).count()
            << " ms after the cancel\n";
  EXPECT_LT(freed_after, kCancelBound);
  EXPECT_EQ(get(big_id).state(), v1::RUN_STATE_CANCELLED);
}

}  // namespace
