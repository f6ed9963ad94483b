// The worker protocol end to end on the test bed (the real serve and worker code over the
// deterministic sine engine of server/core/test_doubles.hpp): a real server process with
// --executor workers on loopback, real `worker` processes, SIGKILL where a machine would
// die. Short lease TTLs (1.5 to 5 s) keep every test within a few seconds; every wait has a
// deadline.
#include <nlohmann/json.hpp>

#include <numbers>

#include "tests/testing/grpc_methods.hpp"
#include "tests/workers/worker_fixture.hpp"

namespace bt = basintwin::testing;
namespace v1 = basintwin::v1;
using namespace std::chrono_literals;

namespace {

constexpr const char* kTestbed = "basintwin-server-testbed";

// A sine run of `duration` s in steps of 0.01 s, each taking `step_us` of wall time.
std::string sine_spec(double duration, int step_us, double amplitude = 0.05) {
  return nlohmann::json{{"name", "sine"},
                        {"wave", {{"focus_amplitude", amplitude}, {"tp", 1.0}}},
                        {"duration", duration},
                        {"dt", 0.01},
                        {"step_sleep_us", step_us}}
      .dump();
}

bool running_with_progress(const v1::Run& run) {
  return run.state() == v1::RUN_STATE_RUNNING && run.progress() > 0.0;
}

class Workers : public bt::WorkerFixture {};

TEST_F(Workers, TwoPullWorkersDrainASweepWithNoRunDoneTwiceAndNoneLost) {
  start_server(kTestbed);
  auto& a = start_worker(kTestbed, {"--pull", "--poll-s", "0.1", "--idle-exit-s", "3"});
  auto& b = start_worker(kTestbed, {"--pull", "--poll-s", "0.1", "--idle-exit-s", "3"});
  // 4 steepness scales x 2 phases = 8 runs of about 0.4 s each.
  v1::SubmitSweepRequest request;
  request.set_base_spec_json(sine_spec(1.0, 4000));
  for (const double scale : {0.5, 1.0, 1.5, 2.0}) request.add_steepness_scales(scale);
  v1::SubmitResponse submitted;
  ASSERT_TRUE(runs_->SubmitSweep(context().get(), request, &submitted).ok());
  ASSERT_EQ(submitted.runs_size(), 8);

  std::set<std::int64_t> expected;
  for (const auto& run : submitted.runs()) {
    expected.insert(run.id());
    const auto done = wait_for_state(run.id(), v1::RUN_STATE_SUCCEEDED, 40s);
    EXPECT_EQ(done.state(), v1::RUN_STATE_SUCCEEDED) << "run " << run.id();
    EXPECT_EQ(done.attempts(), 1) << "run " << run.id();
    EXPECT_FALSE(done.worker().empty());
  }
  ASSERT_EQ(a.wait_for(20s), 0) << a.log();
  ASSERT_EQ(b.wait_for(20s), 0) << b.log();
  const auto by_a = a.succeeded_runs();
  const auto by_b = b.succeeded_runs();
  std::multiset<std::int64_t> all(by_a.begin(), by_a.end());
  all.insert(by_b.begin(), by_b.end());
  EXPECT_EQ(all.size(), 8u) << "runs completed: " << all.size();
  EXPECT_EQ(std::set<std::int64_t>(all.begin(), all.end()), expected);
  EXPECT_FALSE(by_a.empty()) << "worker a did no run";
  EXPECT_FALSE(by_b.empty()) << "worker b did no run";
  // Each run's stored series, fetched back through the server, is the engine's closed form
  // eta = A cos(theta) + A^2 cos(2 theta), theta = 2 pi t / Tp - psi, with A = 0.05 x the
  // run's steepness scale and psi its phase: for the crest twin of scale 1, eta(0) =
  // 0.05 + 0.05^2 = 0.0525 and 101 samples at dt = 0.01 s.
  constexpr double kScales[] = {0.5, 1.0, 1.5, 2.0};
  constexpr double kSeriesAbs = 1e-15;  // the same double arithmetic, bar libm's last bit
  for (const auto& run : submitted.runs()) {
    SCOPED_TRACE("run " + std::to_string(run.id()) + " " + run.case_name());
    ASSERT_GE(run.group_index(), 0);
    ASSERT_LT(run.group_index(), 4);
    const double scale = kScales[run.group_index()];
    const double amplitude = 0.05 * scale;
    const double psi = run.phase_deg() * std::numbers::pi / 180.0;
    v1::StreamSeriesRequest series;
    series.set_run_id(run.id());
    auto ctx = context();
    auto reader = runs_->StreamSeries(ctx.get(), series);
    v1::SeriesChunk chunk;
    std::vector<double> values;
    while (reader->Read(&chunk))
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    ASSERT_TRUE(reader->Finish().ok());
    ASSERT_EQ(values.size(), 101u);
    for (std::size_t i = 0; i < values.size(); ++i) {
      const double theta = 2.0 * std::numbers::pi * static_cast<double>(i) * 0.01 - psi;
      const double expected =
          amplitude * std::cos(theta) + amplitude * amplitude * std::cos(2.0 * theta);
      ASSERT_NEAR(values[i], expected, kSeriesAbs) << "sample " << i;
    }
    if (scale == 1.0 && run.phase_deg() == 0.0) {
      EXPECT_NEAR(values[0], 0.0525, kSeriesAbs);
    }
  }
  // The sweep's pairs were decomposed on the server.
  v1::GetBatchRequest batch_request;
  batch_request.set_batch_id(submitted.batch().id());
  v1::Batch batch;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  do {
    batch = v1::Batch();
    ASSERT_TRUE(runs_->GetBatch(context().get(), batch_request, &batch).ok());
    if (batch.state() == v1::RUN_STATE_SUCCEEDED) break;
    std::this_thread::sleep_for(50ms);
  } while (std::chrono::steady_clock::now() < deadline);
  EXPECT_EQ(batch.state(), v1::RUN_STATE_SUCCEEDED);
}

TEST_F(Workers, AKilledWorkersLeaseExpiresAndTheRunIsRetriedAndSucceeds) {
  start_server(kTestbed);
  const auto id = submit_run(sine_spec(2.0, 5000)).runs(0).id();  // about 1 s
  auto& doomed = start_worker(kTestbed, {"--run", std::to_string(id), "--lease-ttl-s", "1.5"});
  const auto running = wait_for_run(id, running_with_progress, 20s);
  ASSERT_TRUE(running_with_progress(running));
  EXPECT_EQ(doomed.kill_now(), 128 + SIGKILL);
  // The lease expires (1.5 s TTL, reaped within 0.5 s) and the run is queued again.
  const auto requeued = wait_for_state(id, v1::RUN_STATE_QUEUED, 10s);
  ASSERT_EQ(requeued.state(), v1::RUN_STATE_QUEUED);
  EXPECT_EQ(requeued.attempts(), 1);
  // The reaper logs just after the store's change, which the poll above may see first.
  EXPECT_TRUE(server_->wait_for_log("expired (attempt 1 of 3); queued again")) << server_->log();
  auto& second = start_worker(kTestbed, {"--run", std::to_string(id), "--lease-ttl-s", "1.5"});
  EXPECT_EQ(second.wait_for(30s), 0) << second.log();
  const auto done = get_run(id);
  EXPECT_EQ(done.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(done.attempts(), 2);
  // The stored version orders the run's records across the retry, where the state goes back
  // (RUNNING, QUEUED, RUNNING) and the progress with it (runs.proto, Run.version): stored at
  // 1, leased and reported since.
  EXPECT_GE(running.version(), 2);
  EXPECT_GT(requeued.version(), running.version());
  EXPECT_GT(done.version(), requeued.version());
  // The CLI shows who ran it and how often it was started.
  const auto shown = bt::run_process(bt::project_binary("basintwin"),
                                     {"--server", server_->address(), "show", std::to_string(id)});
  EXPECT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_NE(shown.out.find("attempts   2"), std::string::npos) << shown.out;
  EXPECT_NE(shown.out.find("worker     " + done.worker()), std::string::npos) << shown.out;
}

TEST_F(Workers, ARunWhoseWorkerDiesEveryTimeEndsFailedNamingTheAttempts) {
  start_server(kTestbed, {"--max-attempts", "2"});
  const auto id = submit_run(sine_spec(20.0, 5000)).runs(0).id();
  for (int attempt = 1; attempt <= 2; ++attempt) {
    auto& doomed = start_worker(kTestbed, {"--run", std::to_string(id), "--lease-ttl-s", "1"});
    const auto running = wait_for_run(
        id,
        [&](const v1::Run& run) { return running_with_progress(run) && run.attempts() == attempt; },
        20s);
    ASSERT_TRUE(running_with_progress(running)) << "attempt " << attempt;
    doomed.kill_now();
    if (attempt == 1) {
      ASSERT_EQ(wait_for_state(id, v1::RUN_STATE_QUEUED, 10s).state(), v1::RUN_STATE_QUEUED);
    }
  }
  const auto failed = wait_for_state(id, v1::RUN_STATE_FAILED, 10s);
  ASSERT_EQ(failed.state(), v1::RUN_STATE_FAILED);
  EXPECT_EQ(failed.attempts(), 2);
  EXPECT_NE(failed.error().find("started 2 times (max_attempts 2)"), std::string::npos)
      << failed.error();
  EXPECT_NE(failed.error().find("stopped renewing its lease"), std::string::npos) << failed.error();
}

TEST_F(Workers, WorkersWithoutTheTokenAreRefused) {
  const auto token_file = temp_path() / "token";
  std::ofstream(token_file) << "worker-token-0123456789abcdef\n";
  const auto wrong_file = temp_path() / "wrong";
  std::ofstream(wrong_file) << "not-the-token-0123456789abcdef\n";
  start_server(kTestbed, {"--auth-token-file", token_file.string()});
  token_ = "worker-token-0123456789abcdef";
  const auto id = submit_run(sine_spec(0.5, 0)).runs(0).id();

  auto& none = start_worker(kTestbed, {"--run", std::to_string(id)});
  EXPECT_EQ(none.wait_for(20s), 9) << none.log();
  EXPECT_NE(none.log().find("UNAUTHENTICATED"), std::string::npos) << none.log();
  auto& wrong = start_worker(kTestbed, {"--pull", "--token-file", wrong_file.string()});
  EXPECT_EQ(wrong.wait_for(20s), 9) << wrong.log();
  EXPECT_EQ(get_run(id).state(), v1::RUN_STATE_QUEUED);
  EXPECT_EQ(get_run(id).attempts(), 0);
  // A raw call without the token, on every method of the service (from its descriptor, so a
  // new method is included), unary and client-streaming alike.
  const auto* service =
      v1::LeaseRunRequest::descriptor()->file()->FindServiceByName("WorkerService");
  ASSERT_NE(service, nullptr);
  const auto calls =
      bt::call_every_method(channel_, *service, {}, std::chrono::milliseconds(20000));
  EXPECT_GE(calls.size(), 6u);  // LeaseRun ... FailRun, UploadChannels among them
  for (const auto& call : calls) {
    EXPECT_EQ(call.status.error_code(), grpc::StatusCode::UNAUTHENTICATED)
        << call.method << ": " << call.status.error_message();
  }
  // None of them touched the run.
  EXPECT_EQ(get_run(id).state(), v1::RUN_STATE_QUEUED);
  EXPECT_EQ(get_run(id).attempts(), 0);

  // A bad command line is exit 3, naming what is wrong.
  const auto neither =
      bt::run_process(bt::project_binary(kTestbed), {"worker", "--server", server_->address()});
  EXPECT_EQ(neither.exit_code, 3) << neither.err;
  EXPECT_NE(neither.err.find("--run ID"), std::string::npos) << neither.err;
  const auto unreadable = bt::run_process(bt::project_binary(kTestbed),
                                          {"worker", "--server", server_->address(), "--pull",
                                           "--token-file", (temp_path() / "missing").string()});
  EXPECT_EQ(unreadable.exit_code, 3) << unreadable.err;
  EXPECT_NE(unreadable.err.find("token-file = "), std::string::npos) << unreadable.err;

  auto& right =
      start_worker(kTestbed, {"--run", std::to_string(id), "--token-file", token_file.string()});
  EXPECT_EQ(right.wait_for(20s), 0) << right.log();
  EXPECT_EQ(get_run(id).state(), v1::RUN_STATE_SUCCEEDED);
}

TEST_F(Workers, AStaleLeaseIsRefusedOnEveryCallAndUploadsAreChecked) {
  start_server(kTestbed);
  const auto id = submit_run(sine_spec(0.5, 0)).runs(0).id();
  v1::LeaseRunRequest lease_request;
  lease_request.set_run_id(id);
  lease_request.set_lease_ttl_s(1.0);
  lease_request.mutable_worker()->set_host("test-host");
  lease_request.mutable_worker()->set_pid(42);
  v1::LeaseRunResponse old_lease;
  ASSERT_TRUE(worker_stub_->LeaseRun(context().get(), lease_request, &old_lease).ok());
  ASSERT_TRUE(old_lease.leased());
  EXPECT_EQ(old_lease.run().state(), v1::RUN_STATE_RUNNING);
  EXPECT_EQ(old_lease.run().spec_json(), get_run(id).spec_json());
  EXPECT_NE(old_lease.run().spec_json().find("\"step_sleep_us\":0"), std::string::npos);
  EXPECT_EQ(old_lease.run().worker(), "test-host pid 42");
  EXPECT_EQ(old_lease.lease_ttl_s(), 1.0);
  // Leasing a RUNNING run, or an unknown one, names what is wrong.
  v1::LeaseRunResponse again;
  auto status = worker_stub_->LeaseRun(context().get(), lease_request, &again);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("RUNNING"), std::string::npos) << status.error_message();
  lease_request.set_run_id(999);
  EXPECT_EQ(worker_stub_->LeaseRun(context().get(), lease_request, &again).error_code(),
            grpc::StatusCode::NOT_FOUND);
  lease_request.set_run_id(id);
  lease_request.set_lease_ttl_s(0.2);
  status = worker_stub_->LeaseRun(context().get(), lease_request, &again);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("lease_ttl_s = 0.2"), std::string::npos)
      << status.error_message();

  // Not renewed: the lease expires and the run is queued again; a new lease takes it.
  ASSERT_EQ(wait_for_state(id, v1::RUN_STATE_QUEUED, 10s).state(), v1::RUN_STATE_QUEUED);
  lease_request.set_lease_ttl_s(30.0);
  lease_request.set_run_id(0);
  v1::LeaseRunResponse lease;
  ASSERT_TRUE(worker_stub_->LeaseRun(context().get(), lease_request, &lease).ok());
  ASSERT_TRUE(lease.leased());
  EXPECT_EQ(lease.run().id(), id);
  EXPECT_EQ(lease.run().attempts(), 2);

  const auto expect_stale = [&](const grpc::Status& refused, const char* what) {
    EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << what;
    EXPECT_NE(refused.error_message().find("lease_id"), std::string::npos)
        << what << ": " << refused.error_message();
    EXPECT_NE(refused.error_message().find("run " + std::to_string(id)), std::string::npos)
        << what << ": " << refused.error_message();
  };
  v1::ReportProgressRequest progress;
  progress.set_run_id(id);
  progress.set_lease_id(old_lease.lease_id());
  progress.set_fraction(0.9);
  v1::LeaseStatusResponse lease_status;
  expect_stale(worker_stub_->ReportProgress(context().get(), progress, &lease_status),
               "ReportProgress");
  v1::RenewLeaseRequest renew;
  renew.set_run_id(id);
  renew.set_lease_id(old_lease.lease_id());
  expect_stale(worker_stub_->RenewLease(context().get(), renew, &lease_status), "RenewLease");
  const auto upload = [&](const std::string& lease_id, std::vector<v1::ChannelUploadChunk> chunks) {
    v1::UploadChannelsResponse response;
    auto ctx = context();
    auto writer = worker_stub_->UploadChannels(ctx.get(), &response);
    for (auto& chunk : chunks) {
      chunk.set_run_id(id);
      chunk.set_lease_id(lease_id);
      if (!writer->Write(chunk)) break;
    }
    writer->WritesDone();
    return writer->Finish();
  };
  const auto chunk_of = [](std::int64_t total, std::int64_t first, std::int64_t count) {
    v1::ChannelUploadChunk chunk;
    chunk.set_channel("eta.WG1");
    chunk.set_start_time_s(0.0);
    chunk.set_dt_s(0.01);
    chunk.set_total_samples(total);
    chunk.set_first_index(first);
    for (std::int64_t i = first; i < first + count; ++i) chunk.add_values(1e-3 * i);
    return chunk;
  };
  expect_stale(upload(old_lease.lease_id(), {chunk_of(3, 0, 3)}), "UploadChannels");
  v1::CompleteRunRequest complete;
  complete.set_run_id(id);
  complete.set_lease_id(old_lease.lease_id());
  complete.add_channels("eta.WG1");
  v1::CompleteRunResponse completed;
  expect_stale(worker_stub_->CompleteRun(context().get(), complete, &completed), "CompleteRun");
  v1::FailRunRequest fail;
  fail.set_run_id(id);
  fail.set_lease_id(old_lease.lease_id());
  fail.set_error("late");
  v1::FailRunResponse failed;
  expect_stale(worker_stub_->FailRun(context().get(), fail, &failed), "FailRun");
  EXPECT_EQ(get_run(id).state(), v1::RUN_STATE_RUNNING);
  EXPECT_EQ(get_run(id).progress(), 0.0);

  // Upload checks under the valid lease: chunk size, order, completeness.
  status = upload(lease.lease_id(), {chunk_of(70000, 0, 65537)});
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("65536"), std::string::npos) << status.error_message();
  status = upload(lease.lease_id(), {chunk_of(6, 0, 3), chunk_of(6, 4, 2)});
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("first_index = 4"), std::string::npos)
      << status.error_message();
  status = upload(lease.lease_id(), {chunk_of(6, 0, 3)});
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("ended after 3 samples"), std::string::npos)
      << status.error_message();
  // Nothing of the refused uploads was staged: completing now names the missing channel.
  complete.set_lease_id(lease.lease_id());
  status = worker_stub_->CompleteRun(context().get(), complete, &completed);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("not uploaded: eta.WG1"), std::string::npos)
      << status.error_message();

  ASSERT_TRUE(upload(lease.lease_id(), {chunk_of(5, 0, 3), chunk_of(5, 3, 2)}).ok());
  ASSERT_TRUE(worker_stub_->CompleteRun(context().get(), complete, &completed).ok());
  EXPECT_EQ(completed.run().state(), v1::RUN_STATE_SUCCEEDED);
  v1::StreamSeriesRequest series;
  series.set_run_id(id);
  auto ctx = context();
  auto reader = runs_->StreamSeries(ctx.get(), series);
  v1::SeriesChunk chunk;
  std::vector<double> values;
  while (reader->Read(&chunk))
    values.insert(values.end(), chunk.values().begin(), chunk.values().end());
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_EQ(values, (std::vector<double>{0.0, 1e-3, 2e-3, 3e-3, 4e-3}));
  // The finished run refuses even its own lease.
  expect_stale(worker_stub_->CompleteRun(context().get(), complete, &completed), "after SUCCEEDED");
}

TEST_F(Workers, CancellingALeasedRunStopsItsWorkerAndTheRunEndsCancelled) {
  start_server(kTestbed);
  const auto id = submit_run(sine_spec(20.0, 5000)).runs(0).id();  // about 10 s
  auto& worker = start_worker(kTestbed, {"--run", std::to_string(id), "--lease-ttl-s", "1.5"});
  ASSERT_TRUE(running_with_progress(wait_for_run(id, running_with_progress, 20s)));
  v1::CancelRunRequest cancel;
  cancel.set_run_id(id);
  v1::Run cancelled;
  ASSERT_TRUE(runs_->CancelRun(context().get(), cancel, &cancelled).ok());
  // The next renewal (every 0.5 s) tells the worker; it stops and exits 7.
  EXPECT_EQ(worker.wait_for(10s), 7) << worker.log();
  EXPECT_NE(worker.log().find("was cancelled"), std::string::npos) << worker.log();
  const auto run = get_run(id);
  EXPECT_EQ(run.state(), v1::RUN_STATE_CANCELLED);
  v1::ListChannelsRequest channels;
  channels.set_run_id(id);
  v1::ListChannelsResponse listed;
  EXPECT_EQ(runs_->ListChannels(context().get(), channels, &listed).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

TEST_F(Workers, SigtermGivesTheRunBackToTheQueue) {
  start_server(kTestbed);
  const auto id = submit_run(sine_spec(20.0, 5000)).runs(0).id();
  auto& worker = start_worker(kTestbed, {"--run", std::to_string(id), "--lease-ttl-s", "5"});
  ASSERT_TRUE(running_with_progress(wait_for_run(id, running_with_progress, 20s)));
  worker.signal(SIGTERM);
  EXPECT_EQ(worker.wait_for(10s), 12) << worker.log();
  const auto run = get_run(id);
  EXPECT_EQ(run.state(), v1::RUN_STATE_QUEUED);
  EXPECT_EQ(run.attempts(), 1);
  EXPECT_TRUE(server_->wait_for_log("given back")) << server_->log();
}

TEST_F(Workers, ASecondServerOnTheWorkersPortIsRefused) {
  start_server(kTestbed);
  // Workers dial one address; two servers sharing it would split their calls between two
  // databases (gRPC's default SO_REUSEPORT). The second one must not start.
  const auto second = bt::run_process(
      bt::project_binary(kTestbed), {"serve", "--data-dir", (temp_path() / "other").string(),
                                     "--grpc-listen", server_->address(), "--executor", "workers"});
  EXPECT_EQ(second.exit_code, 1) << second.err;
  EXPECT_NE(second.err.find("cannot listen there"), std::string::npos) << second.err;
  const auto id = submit_run(sine_spec(0.2, 0)).runs(0).id();
  auto& worker = start_worker(kTestbed, {"--run", std::to_string(id)});
  EXPECT_EQ(worker.wait_for(20s), 0) << worker.log();
}

TEST_F(Workers, AfterAServerKillTheLeasedRunIsNotRequeuedAndItsWorkerFinishesIt) {
  start_server(kTestbed);
  const int port = server_->port();
  auto& worker = start_worker(kTestbed, {"--pull", "--lease-ttl-s", "5", "--idle-exit-s", "4"});
  const auto id = submit_run(sine_spec(6.0, 5000)).runs(0).id();  // about 3 s
  ASSERT_TRUE(running_with_progress(wait_for_run(id, running_with_progress, 20s)));
  EXPECT_EQ(server_->kill_now(), 128 + SIGKILL);
  start_server(kTestbed, {}, port, "server2.log");
  const auto done = wait_for_state(id, v1::RUN_STATE_SUCCEEDED, 30s);
  EXPECT_NE(server_->log().find("1 run(s) RUNNING under a worker lease keep it"), std::string::npos)
      << server_->log();
  EXPECT_EQ(done.state(), v1::RUN_STATE_SUCCEEDED);
  EXPECT_EQ(done.attempts(), 1);
  EXPECT_EQ(worker.wait_for(30s), 0) << worker.log();
  EXPECT_EQ(worker.succeeded_runs(), std::vector<std::int64_t>{id}) << worker.log();
  EXPECT_EQ(worker.log().find("leased run " + std::to_string(id)),
            worker.log().rfind("leased run " + std::to_string(id)))
      << "the run was leased twice:\n"
      << worker.log();
  EXPECT_EQ(server_->log().find("queued again"), std::string::npos) << server_->log();
}

}  // namespace
