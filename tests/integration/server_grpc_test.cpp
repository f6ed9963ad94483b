// The real serve command as a process on loopback (basintwin-server-testbed: the same
// serve code over the deterministic sine engine of server/core/test_doubles.hpp), driven
// over gRPC: a pair from submission through watch to its streamed series and
// decomposition; errors by status code; cancellation; queue overflow; uploads and their
// size limit; the token rule; health checking; and kill -9 followed by a restart on the
// same data directory.
#include <fcntl.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "server/storage/sqlite.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/grpc_upload.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/temp_dir.hpp"

extern char** environ;

namespace basintwin {
namespace {

using namespace std::chrono_literals;
namespace v1 = basintwin::v1;
namespace bt = basintwin::testing;
using basintwin::testing::TempDirTest;

// A loaded 2-core machine can be slow; every wait is on an event, this only bounds it.
constexpr auto kWaitLimit = 60s;

// The server as a child process; its stderr goes to a file so its log can be read.
class ServerProcess {
 public:
  ServerProcess(const std::filesystem::path& data_dir, std::vector<std::string> extra,
                const std::filesystem::path& log_path)
      : log_path_(log_path) {
    std::vector<std::string> args{testing::project_binary("basintwin-server-testbed").string(),
                                  "serve",
                                  "--data-dir",
                                  data_dir.string(),
                                  "--grpc-listen",
                                  "127.0.0.1:0",
                                  "--grace",
                                  "0.5"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_path.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) {
      throw std::runtime_error("cannot start the server test bed");
    }
    posix_spawn_file_actions_destroy(&actions);
  }
  ~ServerProcess() {
    if (pid_ > 0) stop(SIGKILL);
  }

  // Waits for "listening on 127.0.0.1:PORT" after `skip` earlier such lines; 0 if the
  // process died first.
  int wait_for_port(std::size_t skip = 0) {
    const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
    while (std::chrono::steady_clock::now() < give_up) {
      const std::string text = log();
      std::size_t at = 0;
      for (std::size_t seen = 0;; ++seen) {
        at = text.find("listening on 127.0.0.1:", at);
        if (at == std::string::npos) break;
        at += 23;
        if (seen == skip) return std::stoi(text.substr(at));
      }
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        exit_status_ = status;
        return 0;
      }
      std::this_thread::sleep_for(10ms);
    }
    return 0;
  }
  // Sends the signal and waits for the exit; returns the wait status.
  int stop(int signal_number) {
    if (pid_ <= 0) return exit_status_;
    kill(pid_, signal_number);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = 0;
    exit_status_ = status;
    return status;
  }
  std::string log() const {
    std::ifstream in(log_path_);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  std::filesystem::path log_path_;
  pid_t pid_ = 0;
  int exit_status_ = 0;
};

std::unique_ptr<v1::Runs::Stub> connect(int port) {
  auto channel =
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  return v1::Runs::NewStub(channel);
}

void set_deadline(grpc::ClientContext& context) {
  context.set_deadline(std::chrono::system_clock::now() + kWaitLimit);
}

std::string sine_spec(double amplitude, const std::string& extra = "") {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":2.0,"dt":0.01)" + extra + "}";
}

// Watches a batch to its final state over the WatchBatch stream.
v1::Batch watch_batch(v1::Runs::Stub& stub, std::int64_t batch_id, int* updates = nullptr) {
  grpc::ClientContext context;
  set_deadline(context);
  v1::WatchBatchRequest request;
  request.set_batch_id(batch_id);
  auto reader = stub.WatchBatch(&context, request);
  v1::Batch batch;
  v1::Batch last;
  int count = 0;
  while (reader->Read(&batch)) {
    last = batch;
    ++count;
  }
  const auto status = reader->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  if (updates) *updates = count;
  return last;
}

// Reassembles streamed chunks into whole channels.
std::map<std::string, std::vector<double>> read_stream(grpc::ClientReader<v1::SeriesChunk>& reader,
                                                       int* chunk_count = nullptr) {
  std::map<std::string, std::vector<double>> channels;
  v1::SeriesChunk chunk;
  int count = 0;
  while (reader.Read(&chunk)) {
    auto& values = channels[chunk.channel()];
    EXPECT_EQ(static_cast<std::int64_t>(values.size()), chunk.first_index()) << "out of order";
    values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    ++count;
  }
  if (chunk_count) *chunk_count = count;
  return channels;
}

class ServerGrpcTest : public TempDirTest {
 protected:
  std::filesystem::path data_dir() const { return temp_path() / "data"; }
  std::unique_ptr<ServerProcess> start(std::vector<std::string> extra = {}) {
    auto server =
        std::make_unique<ServerProcess>(data_dir(), std::move(extra), temp_path() / "server.log");
    port_ = server->wait_for_port(starts_++);
    EXPECT_GT(port_, 0) << server->log();
    return server;
  }
  int port_ = 0;
  std::size_t starts_ = 0;
};

TEST_F(ServerGrpcTest, PairRunsToItsDecompositionAndSeriesStreamInChunks) {
  auto server = start();
  auto stub = connect(port_);
  grpc::ClientContext submit_context;
  set_deadline(submit_context);
  v1::SubmitPairRequest request;
  request.add_base_specs_json(sine_spec(0.05, R"(,"step_sleep_us":300)"));
  v1::SubmitResponse submitted;
  const auto status = stub->SubmitPair(&submit_context, request, &submitted);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(submitted.runs_size(), 2);
  EXPECT_EQ(submitted.batch().kind(), v1::BATCH_KIND_PAIR);

  int updates = 0;
  const v1::Batch done = watch_batch(*stub, submitted.batch().id(), &updates);
  ASSERT_EQ(done.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_GE(updates, 2) << "the watch should see the batch before and after it finished";

  // Both runs' series in 64-sample chunks: 201 samples = 4 chunks per channel.
  std::vector<std::vector<double>> records;
  for (const auto& run : submitted.runs()) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::StreamSeriesRequest series;
    series.set_run_id(run.id());
    series.mutable_selection()->set_chunk_samples(64);
    auto reader = stub->StreamSeries(&context, series);
    int chunks = 0;
    auto channels = read_stream(*reader, &chunks);
    ASSERT_TRUE(reader->Finish().ok());
    EXPECT_EQ(chunks, 4);
    ASSERT_EQ(channels["eta.WG1"].size(), 201u);
    records.push_back(channels["eta.WG1"]);
  }

  grpc::ClientContext decomposition_context;
  set_deadline(decomposition_context);
  v1::GetDecompositionRequest get;
  get.set_batch_id(done.id());
  v1::Decomposition decomposition;
  ASSERT_TRUE(stub->GetDecomposition(&decomposition_context, get, &decomposition).ok());
  EXPECT_EQ(decomposition.state(), v1::DECOMPOSITION_STATE_SUCCEEDED);
  EXPECT_EQ(decomposition.parts_size(), 2);

  // The served odd part is the offline half-difference of the two served records, exactly
  // (same operations on the same doubles).
  grpc::ClientContext parts_context;
  set_deadline(parts_context);
  v1::StreamDecompositionRequest parts;
  parts.set_batch_id(done.id());
  parts.mutable_selection()->add_channels("eta.WG1.odd");
  auto reader = stub->StreamDecomposition(&parts_context, parts);
  auto odd = read_stream(*reader)["eta.WG1.odd"];
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_EQ(odd.size(), 201u);
  for (std::size_t i = 0; i < odd.size(); ++i) {
    ASSERT_EQ(odd[i], 0.5 * (records[0][i] - records[1][i])) << i;
  }
  EXPECT_EQ(server->stop(SIGTERM), 0) << "SIGTERM should drain and exit 0\n" << server->log();
  EXPECT_NE(server->log().find("SIGTERM: draining"), std::string::npos);
}

TEST_F(ServerGrpcTest, ErrorsArriveWithTheirStatusCodeAndNameTheField) {
  auto server = start({"--workers", "1"});
  auto stub = connect(port_);
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::SubmitRunRequest request;
    request.set_spec_json(sine_spec(-0.2));
    v1::SubmitResponse response;
    const auto status = stub->SubmitRun(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("wave.focus_amplitude = -0.2"), std::string::npos)
        << status.error_message();
  }
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetRunRequest request;
    request.set_run_id(4242);
    v1::Run response;
    const auto status = stub->GetRun(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_NE(status.error_message().find("4242"), std::string::npos);
  }
  // A pair whose crest blocks: its decomposition is FAILED_PRECONDITION; cancel it.
  v1::SubmitResponse pair;
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::SubmitPairRequest request;
    request.add_base_specs_json(sine_spec(0.05, R"(,"block":true)"));
    ASSERT_TRUE(stub->SubmitPair(&context, request, &pair).ok());
  }
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::GetDecompositionRequest request;
    request.set_batch_id(pair.batch().id());
    v1::Decomposition response;
    const auto status = stub->GetDecomposition(&context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_NE(status.error_message().find("is incomplete"), std::string::npos);
  }
  {
    grpc::ClientContext context;
    set_deadline(context);
    v1::CancelBatchRequest request;
    request.set_batch_id(pair.batch().id());
    v1::Batch response;
    ASSERT_TRUE(stub->CancelBatch(&context, request, &response).ok());
  }
  EXPECT_EQ(watch_batch(*stub, pair.batch().id()).state(), v1::RUN_STATE_CANCELLED);
}

TEST_F(ServerGrpcTest, AFullQueueIsResourceExhausted) {
  auto server = start({"--workers", "1", "--max-queued-runs", "2"});
  auto stub = connect(port_);
  const auto submit = [&](double amplitude) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::SubmitRunRequest request;
    request.set_spec_json(sine_spec(amplitude, R"(,"block":true)"));
    v1::SubmitResponse response;
    return stub->SubmitRun(&context, request, &response);
  };
  // Whether or not the worker has taken the first run yet, three submissions cannot all
  // fit after the first: one of the last two is refused.
  ASSERT_TRUE(submit(0.01).ok());
  ASSERT_TRUE(submit(0.02).ok());
  const auto third = submit(0.03);
  const auto fourth = submit(0.04);
  const bool refused = third.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED ||
                       fourth.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED;
  EXPECT_TRUE(refused) << third.error_message() << " / " << fourth.error_message();
  const auto& message = third.ok() ? fourth.error_message() : third.error_message();
  EXPECT_NE(message.find("the queue is full"), std::string::npos) << message;
}

TEST_F(ServerGrpcTest, MeasuredUploadsPairAndOversizedOnesAreRefused) {
  auto server = start({"--max-upload-samples", "1000"});
  auto stub = connect(port_);
  const auto upload = [&](double phase, std::int64_t batch_id, int samples,
                          v1::UploadResponse* response) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::UploadMetadata metadata;
    metadata.set_case_name("F11-basin");
    metadata.set_phase_deg(phase);
    metadata.set_batch_id(batch_id);
    metadata.set_new_batch_kind(v1::BATCH_KIND_PAIR);
    (*metadata.mutable_units())["eta.WG1"] = "m";
    const double sign = phase == 0 ? 1.0 : -1.0;
    bt::UploadChannel channel{"eta.WG1", 0.0, 0.01, std::vector<double>(samples)};
    for (int i = 0; i < samples; ++i)
      channel.values[i] = sign * 0.05 * std::cos(0.0628 * i) + 0.002;
    return bt::upload_measured_run(*stub, context, metadata, {channel}, *response, 100);
  };
  v1::UploadResponse crest;
  ASSERT_TRUE(upload(0, 0, 201, &crest).ok());
  EXPECT_EQ(crest.run().source(), v1::RUN_SOURCE_MEASURED);
  v1::UploadResponse trough;
  ASSERT_TRUE(upload(180, crest.batch().id(), 201, &trough).ok());
  EXPECT_EQ(watch_batch(*stub, crest.batch().id()).state(), v1::RUN_STATE_SUCCEEDED);

  v1::UploadResponse big;
  const auto status = upload(0, 0, 5000, &big);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
}

TEST_F(ServerGrpcTest, HealthCheckingIsOn) {
  auto server = start();
  auto channel =
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port_), grpc::InsecureChannelCredentials());
  // grpc.health.v1.Health/Check with an empty HealthCheckRequest (zero bytes); the answer
  // HealthCheckResponse{status: SERVING = 1} is the two bytes 08 01.
  grpc::GenericStub generic(channel);
  grpc::ClientContext context;
  set_deadline(context);
  grpc::ByteBuffer request;
  grpc::ByteBuffer response;
  grpc::Slice empty("");
  request = grpc::ByteBuffer(&empty, 1);
  std::mutex mutex;
  std::condition_variable done;
  bool finished = false;
  grpc::Status status;
  generic.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request,
                    &response, [&](grpc::Status s) {
                      std::lock_guard lock(mutex);
                      status = s;
                      finished = true;
                      done.notify_all();
                    });
  std::unique_lock lock(mutex);
  ASSERT_TRUE(done.wait_for(lock, kWaitLimit, [&] { return finished; }));
  ASSERT_TRUE(status.ok()) << status.error_message();
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const auto& slice : slices) bytes += std::string(slice.begin(), slice.end());
  EXPECT_EQ(bytes, std::string("\x08\x01", 2));
}

TEST_F(ServerGrpcTest, ATokenIsRequiredWhenConfiguredAndBeyondLoopback) {
  const auto token_file = temp_path() / "token";
  std::ofstream(token_file) << "0123456789abcdef-secret\n";
  auto server = start({"--auth-token-file", token_file.string()});
  auto stub = connect(port_);
  v1::ListRunsRequest request;
  v1::ListRunsResponse response;
  {
    grpc::ClientContext context;
    set_deadline(context);
    EXPECT_EQ(stub->ListRuns(&context, request, &response).error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    set_deadline(context);
    context.AddMetadata("authorization", "Bearer 0123456789abcdef-secret");
    EXPECT_TRUE(stub->ListRuns(&context, request, &response).ok());
  }
  for (const char* scheme : {"bearer", "BEARER"}) {  // RFC 7235: case-insensitive
    grpc::ClientContext context;
    set_deadline(context);
    context.AddMetadata("authorization", std::string(scheme) + " 0123456789abcdef-secret");
    const auto status = stub->ListRuns(&context, request, &response);
    EXPECT_TRUE(status.ok()) << scheme << ": " << status.error_message();
  }
  server->stop(SIGTERM);
  const auto refused = testing::run_process(
      testing::project_binary("basintwin-server-testbed"),
      {"serve", "--data-dir", data_dir().string(), "--grpc-listen", "0.0.0.0:0"});
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("needs --auth-token-file"), std::string::npos) << refused.err;
}

TEST_F(ServerGrpcTest, KillNineThenRestartFinishesEveryAcknowledgedRun) {
  std::vector<std::int64_t> acknowledged;
  {
    auto server = start({"--workers", "1"});
    auto stub = connect(port_);
    for (int i = 0; i < 4; ++i) {
      grpc::ClientContext context;
      set_deadline(context);
      v1::SubmitRunRequest request;
      // Slow enough (about 0.4 s each) that the kill finds one running and others queued.
      request.set_spec_json(sine_spec(0.01 * (i + 1), R"(,"step_sleep_us":2000)"));
      v1::SubmitResponse response;
      ASSERT_TRUE(stub->SubmitRun(&context, request, &response).ok());
      acknowledged.push_back(response.runs(0).id());
    }
    // Wait until the first run is RUNNING, then kill -9.
    const auto give_up = std::chrono::steady_clock::now() + kWaitLimit;
    for (;;) {
      grpc::ClientContext context;
      set_deadline(context);
      v1::GetRunRequest get;
      get.set_run_id(acknowledged[0]);
      v1::Run run;
      ASSERT_TRUE(stub->GetRun(&context, get, &run).ok());
      if (run.state() == v1::RUN_STATE_RUNNING) break;
      ASSERT_LT(std::chrono::steady_clock::now(), give_up);
      std::this_thread::sleep_for(5ms);
    }
    const int status = server->stop(SIGKILL);
    ASSERT_TRUE(WIFSIGNALED(status));
  }
  {
    // The database as the killed process left it: sound, nothing acknowledged lost.
    server::sqlite::Connection raw(data_dir() / server::kDatabaseFileName);
    EXPECT_EQ(raw.query_text("PRAGMA integrity_check"), "ok");
    EXPECT_EQ(raw.query_int("SELECT COUNT(*) FROM runs"), 4);
    EXPECT_GE(raw.query_int("SELECT COUNT(*) FROM runs WHERE state = 'RUNNING'"), 1);
  }
  auto server = start({"--workers", "1"});
  auto stub = connect(port_);
  for (const auto id : acknowledged) {
    grpc::ClientContext context;
    set_deadline(context);
    v1::WatchRunRequest request;
    request.set_run_id(id);
    auto reader = stub->WatchRun(&context, request);
    v1::Run run;
    v1::Run last;
    while (reader->Read(&run)) last = run;
    ASSERT_TRUE(reader->Finish().ok());
    EXPECT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << "run " << id;
  }
  EXPECT_NE(server->log().find("queued again"), std::string::npos) << server->log();
  EXPECT_EQ(server->stop(SIGTERM), 0);
  server::sqlite::Connection raw(data_dir() / server::kDatabaseFileName);
  EXPECT_EQ(raw.query_text("PRAGMA integrity_check"), "ok");
}

}  // namespace
}  // namespace basintwin
