// Faults (issue 9), against the server test bed (real serve code, sine engine):
//   - failing runs (the engine throws a std::exception, or something that is not one) end
//     FAILED with a clear error while the server keeps serving, and so does a run past the
//     server's --run-time-limit;
//   - clients that disconnect in the middle of a series stream, many times over, leave the
//     server serving;
//   - write errors: the database file is capped with RLIMIT_FSIZE on the running server (the
//     kernel then fails writes past the cap with EFBIG, as a full disk fails them with ENOSPC;
//     SIGXFSZ is ignored, inherited from this process). Submissions are refused with a clear
//     error, reads keep working, nothing stored before is damaged; once the cap is lifted the
//     server accepts and completes new runs, and PRAGMA integrity_check is ok.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "server/storage/sqlite.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;

std::string spec(double amplitude, const std::string& extra = "") {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", amplitude);
  return std::string(R"({"name":"faults","wave":{"type":"focused","focus_amplitude":)") + buf +
         R"(,"tp":1.0},"duration":2.0,"dt":0.01)" + extra + "}";
}

void limit(grpc::ClientContext& c) { c.set_deadline(std::chrono::system_clock::now() + 30s); }

class Faults : public testing::TempDirTest {
 protected:
  void SetUp() override {
    testing::TempDirTest::SetUp();
    std::filesystem::create_directories(temp_path() / "data");
    // Ignored signals stay ignored across exec: the server then sees EFBIG, not SIGXFSZ, when
    // a write passes its file size cap (WriteErrors... below).
    ::signal(SIGXFSZ, SIG_IGN);
    server_ = std::make_unique<testing::ServerProcess>(
        testing::project_binary("basintwin-server-testbed"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:{port}", "--workers", "2",
                                 "--run-time-limit", "3"},
        temp_path() / "server.log");
    stub_ = v1::Runs::NewStub(
        grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  }

  grpc::Status submit(const std::string& spec_json, std::int64_t* id) {
    grpc::ClientContext context;
    limit(context);
    v1::SubmitRunRequest request;
    request.set_spec_json(spec_json);
    request.set_fresh(true);
    v1::SubmitResponse response;
    const auto status = stub_->SubmitRun(&context, request, &response);
    if (status.ok()) *id = response.runs(0).id();
    return status;
  }

  v1::Run wait(std::int64_t id) {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 60s);
    v1::WatchRunRequest request;
    request.set_run_id(id);
    auto reader = stub_->WatchRun(&context, request);
    v1::Run run, last;
    while (reader->Read(&run)) last = run;
    EXPECT_TRUE(reader->Finish().ok());
    return last;
  }

  std::vector<double> series(std::int64_t id) {
    grpc::ClientContext context;
    limit(context);
    v1::StreamSeriesRequest request;
    request.set_run_id(id);
    auto reader = stub_->StreamSeries(&context, request);
    std::vector<double> values;
    v1::SeriesChunk chunk;
    while (reader->Read(&chunk))
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    EXPECT_TRUE(reader->Finish().ok());
    return values;
  }

  std::unique_ptr<testing::ServerProcess> server_;
  std::unique_ptr<v1::Runs::Stub> stub_;
};

TEST_F(Faults, FailingRunsEndFailedWithTheirErrorAndTheServerCarriesOn) {
  std::int64_t fails = 0, throws_int = 0, fine = 0;
  ASSERT_TRUE(submit(spec(0.02, R"(,"fail":"the solver diverged at t = 1.0 s")"), &fails).ok());
  ASSERT_TRUE(submit(spec(0.03, R"(,"throw_int":true)"), &throws_int).ok());
  ASSERT_TRUE(submit(spec(0.04), &fine).ok());
  const auto a = wait(fails);
  EXPECT_EQ(a.state(), v1::RUN_STATE_FAILED);
  EXPECT_NE(a.error().find("the solver diverged at t = 1.0 s"), std::string::npos) << a.error();
  const auto b = wait(throws_int);
  EXPECT_EQ(b.state(), v1::RUN_STATE_FAILED);
  EXPECT_NE(b.error().find("not a std::exception"), std::string::npos) << b.error();
  EXPECT_EQ(wait(fine).state(), v1::RUN_STATE_SUCCEEDED);
}

TEST_F(Faults, ARunPastTheTimeLimitIsStoppedAndFails) {
  std::int64_t slow = 0, fine = 0;
  // 201 steps of 50 ms: 10 s, past the 3 s limit.
  ASSERT_TRUE(submit(spec(0.02, R"(,"step_sleep_us":50000)"), &slow).ok());
  ASSERT_TRUE(submit(spec(0.03), &fine).ok());
  const auto run = wait(slow);
  EXPECT_EQ(run.state(), v1::RUN_STATE_FAILED);
  EXPECT_NE(run.error().find("wall-time limit of 3 s"), std::string::npos) << run.error();
  EXPECT_EQ(wait(fine).state(), v1::RUN_STATE_SUCCEEDED);
}

TEST_F(Faults, ClientsThatLeaveMidStreamDoNotDisturbTheServer) {
  std::int64_t id = 0;
  ASSERT_TRUE(submit(spec(0.05, R"(,"duration":600.0)"), &id).ok());  // 60,001 samples
  ASSERT_EQ(wait(id).state(), v1::RUN_STATE_SUCCEEDED);
  for (int i = 0; i < 30; ++i) {
    grpc::ClientContext context;
    limit(context);
    v1::StreamSeriesRequest request;
    request.set_run_id(id);
    request.mutable_selection()->set_chunk_samples(1000);
    auto reader = stub_->StreamSeries(&context, request);
    v1::SeriesChunk chunk;
    ASSERT_TRUE(reader->Read(&chunk));
    context.TryCancel();  // gone after the first of 61 chunks
    while (reader->Read(&chunk)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  }
  EXPECT_EQ(series(id).size(), 60001u);  // a full read still works
  std::int64_t next = 0;
  ASSERT_TRUE(submit(spec(0.06), &next).ok());
  EXPECT_EQ(wait(next).state(), v1::RUN_STATE_SUCCEEDED);
}

TEST_F(Faults, WriteErrorsRefuseClearlyAndNothingStoredIsDamaged) {
  std::vector<std::pair<std::int64_t, std::vector<double>>> before;
  for (int i = 0; i < 5; ++i) {
    std::int64_t id = 0;
    ASSERT_TRUE(submit(spec(0.01 * (i + 1)), &id).ok());
    ASSERT_EQ(wait(id).state(), v1::RUN_STATE_SUCCEEDED);
    before.emplace_back(id, series(id));
  }
  // Cap every file of the server at the current size of its largest (the WAL or the database):
  // the next write that grows one fails.
  std::uintmax_t largest = 0;
  for (const auto& e : std::filesystem::directory_iterator(temp_path() / "data")) {
    if (e.is_regular_file()) largest = std::max(largest, e.file_size());
  }
  const rlimit cap{static_cast<rlim_t>(largest), RLIM_INFINITY};
  ASSERT_EQ(::prlimit(server_->pid(), RLIMIT_FSIZE, &cap, nullptr), 0);

  int refused = 0;
  std::string message;
  for (int i = 0; i < 40 && refused == 0; ++i) {
    std::int64_t id = 0;
    const auto status = submit(spec(0.5 + 0.001 * i, R"(,"duration":20.0)"), &id);
    if (!status.ok()) {
      ++refused;
      message = status.error_message();
      EXPECT_EQ(status.error_code(), grpc::StatusCode::INTERNAL) << message;
    }
  }
  ASSERT_GT(refused, 0) << "the cap never bit";
  // Clearly: the refusal says it is the server's fault (not the request's), that the store
  // failed, and why: SQLite's text for a failed write (EFBIG here comes back as an I/O
  // error; ENOSPC on a full disk as "database or disk is full").
  EXPECT_EQ(message.rfind("internal error: sqlite: ", 0), 0u) << message;
  EXPECT_TRUE(message.find("disk I/O error") != std::string::npos ||
              message.find("database or disk is full") != std::string::npos)
      << message;
  // Reads keep working and return what was stored.
  for (const auto& [id, values] : before) EXPECT_EQ(series(id), values) << "run " << id;

  const rlimit lifted{RLIM_INFINITY, RLIM_INFINITY};
  ASSERT_EQ(::prlimit(server_->pid(), RLIMIT_FSIZE, &lifted, nullptr), 0);
  std::int64_t after = 0;
  ASSERT_TRUE(submit(spec(0.9), &after).ok());
  EXPECT_EQ(wait(after).state(), v1::RUN_STATE_SUCCEEDED);
  for (const auto& [id, values] : before) EXPECT_EQ(series(id), values) << "run " << id;
  std::cout << "write fault: first refusal said: " << message << "\n";
  EXPECT_EQ(server_->stop(), 0) << server_->log();
  server::sqlite::Connection raw(temp_path() / "data" / server::kDatabaseFileName);
  EXPECT_EQ(raw.query_text("PRAGMA integrity_check"), "ok");
}

}  // namespace
}  // namespace basintwin
