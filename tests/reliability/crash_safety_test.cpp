// Crash safety (issue 9): the server test bed (the real serve code over the deterministic
// sine engine of server/core/test_doubles.hpp) is killed with SIGKILL while one client thread
// submits runs and another uploads measured records, both without pause or cap, and while
// its two workers run and store the backlog; then it is restarted on the same data
// directory, several times over.
//
// Each kill: at a seeded random moment the server is frozen (SIGSTOP), wherever its threads
// are (inside a commit, between a run's channels, in a half-received upload); once each
// client is waiting on it with a call of its own, the frozen server is killed (SIGKILL). The
// kill so lands where the freeze did, and every kill cuts off at least one submission and at
// least one upload: asserted per kill (a call started, never answered), with the calls in
// flight at the very moment of the freeze counted as well. The server runs with
// --max-queued-runs 400, so that the queue stays bounded however far the submitter outpaces
// the workers: a refusal there is RESOURCE_EXHAUSTED naming the limit and nothing else may
// fail before a kill.
//
// Checked:
//   - PRAGMA integrity_check is "ok" after every kill and at the end;
//   - after the last restart every acknowledged submission and upload is stored once, under
//     the id it was acknowledged with, and ends SUCCEEDED;
//   - nothing partial: every stored run, acknowledged or cut off, is one the clients sent
//     (and not one refused at the queue limit), appears once, ends SUCCEEDED and holds its
//     whole record: a simulated run's series
//     equals the engine's closed form (eta = A cos(theta) + A^2 cos(2 theta), theta = 2 pi t
//     / Tp) to 1e-15, an upload's reads back bit for bit as sent, all its samples (the store
//     verifies each channel's checksum on read as well).
// The kill times come from a fixed seed, so a failure replays with the same schedule (the
// exact interleaving still depends on the machine's timing). The default test makes a few
// kills; the soak (CTest label soak, DISABLED_ here so that a plain run skips it) makes 200.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <set>
#include <thread>

#include "basintwin/v1/runs.grpc.pb.h"
#include "server/storage/sqlite.hpp"
#include "server/storage/store.hpp"
#include "tests/testing/grpc_upload.hpp"
#include "tests/testing/process.hpp"
#include "tests/testing/server_process.hpp"
#include "tests/testing/temp_dir.hpp"

namespace basintwin {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace v1 = basintwin::v1;
namespace bt = basintwin::testing;

constexpr unsigned kSeed = 20261213;
constexpr int kCycles = 5;        // the default test: a few kills, a few seconds each
constexpr int kSoakCycles = 200;  // the soak
constexpr auto kCallLimit = 20s;  // bounds every call; a killed server fails them at once
constexpr auto kWaitLimit = 20s;  // bounds each wait for the clients to reach the server
constexpr double kDt = 0.01;
constexpr int kUploadSamples = 1500;
constexpr int kUploadChunk = 250;
// The submitter outpaces the two workers: a queue limit makes the server push back (the
// submitter waits a little after each refusal), so the backlog, and the drain after the last
// kill, stay bounded.
constexpr int kMaxQueuedRuns = 400;
constexpr auto kBackOff = 20ms;
const std::string kUploadPrefix = "crash-upload-";

double upload_value(int index, int i) {
  // Distinct per upload and per sample, and not representable in short decimal form, so a
  // truncated or mixed-up record cannot match by accident.
  return std::sin(0.001 * (i + 1) * (index + 1)) / 3.0 + index;
}

// Submission k's amplitude, 0.01 + 1e-6 k [m], as the text sent and the double both sides read
// from it (so that the closed form below uses the server's number, to the last bit).
std::string amplitude_text(int k) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", 0.01 + 1e-6 * k);
  return buf;
}
double amplitude_of(int k) { return std::stod(amplitude_text(k)); }
int key_of_amplitude(double amplitude) {
  return static_cast<int>(std::lround((amplitude - 0.01) * 1e6));
}

std::string sine_spec(int k) {
  // 201 steps of 0.1 ms wall time each: about 20 ms per run on each of the two workers, so
  // that runs are being executed and stored when a kill lands and the backlog drains.
  return std::string(R"({"name":"crash","wave":{"type":"focused","focus_amplitude":)") +
         amplitude_text(k) + R"(,"tp":1.0},"duration":2.0,"dt":0.01,"step_sleep_us":100})";
}

std::unique_ptr<v1::Runs::Stub> connect(const std::string& address) {
  return v1::Runs::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

void limit(grpc::ClientContext& context) {
  context.set_deadline(std::chrono::system_clock::now() + kCallLimit);
}

// A client thread's calls as the killer sees them.
struct CallTrack {
  std::atomic<bool> in_flight{false};
  std::atomic<int> started{0};
  std::atomic<int> acknowledged{0};
  std::atomic<int> refused{0};  // RESOURCE_EXHAUSTED at --max-queued-runs: back-pressure
  int cut_off() const { return started - acknowledged - refused; }
  // Calls that failed otherwise before the kill: none should.
  std::mutex mutex;
  std::vector<std::string> failed_before_kill;
  void failed(const grpc::Status& status, bool killed) {
    if (killed) return;
    const std::lock_guard lock(mutex);
    failed_before_kill.push_back(std::to_string(status.error_code()) + " " +
                                 status.error_message());
  }
};

bool queue_full(const grpc::Status& status) {
  return status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED &&
         status.error_message().find("max_queued_runs") != std::string::npos;
}

struct Totals {
  int submissions_cut = 0, uploads_cut = 0;              // started, never answered
  int submissions_refused = 0;                           // at the queue limit
  int submissions_at_freeze = 0, uploads_at_freeze = 0;  // in flight at the freeze itself
};

class CrashSafety : public testing::TempDirTest {
 protected:
  std::unique_ptr<testing::ServerProcess> start(int cycle) {
    return std::make_unique<testing::ServerProcess>(
        testing::project_binary("basintwin-server-testbed"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:{port}", "--workers", "2", "--grace",
                                 "0.5", "--max-queued-runs", std::to_string(kMaxQueuedRuns)},
        temp_path() / ("server-" + std::to_string(cycle) + ".log"));
  }
  void expect_sound_database() {
    server::sqlite::Connection raw(temp_path() / "data" / server::kDatabaseFileName);
    EXPECT_EQ(raw.query_text("PRAGMA integrity_check"), "ok");
  }
  void run_kills(int cycles);
};

void CrashSafety::run_kills(int cycles) {
  const auto began = Clock::now();
  std::filesystem::create_directories(temp_path() / "data");
  std::mt19937 rng(kSeed);
  std::uniform_int_distribution<int> freeze_after_ms(150, 900);
  std::mutex mutex;
  std::map<int, std::int64_t> acknowledged_runs;     // k -> run id
  std::map<int, std::int64_t> acknowledged_uploads;  // index -> run id
  std::set<int> refused_runs;                        // k refused at the queue limit
  int next_k = 0, next_upload = 0;                   // everything below was sent at least once
  Totals totals;

  for (int cycle = 0; cycle < cycles; ++cycle) {
    SCOPED_TRACE("kill " + std::to_string(cycle + 1));
    auto server = start(cycle);
    const std::string address = server->address();
    std::atomic<bool> stop{false}, killed{false};
    CallTrack submissions, uploads;
    std::thread submitter([&] {
      auto stub = connect(address);
      while (!stop) {
        int k;
        {
          const std::lock_guard lock(mutex);
          k = next_k++;
        }
        grpc::ClientContext context;
        limit(context);
        v1::SubmitRunRequest request;
        request.set_spec_json(sine_spec(k));
        request.set_fresh(true);
        v1::SubmitResponse response;
        submissions.in_flight = true;
        ++submissions.started;
        const auto status = stub->SubmitRun(&context, request, &response);
        if (status.ok()) {
          const std::lock_guard lock(mutex);
          acknowledged_runs[k] = response.runs(0).id();
          ++submissions.acknowledged;
        } else if (queue_full(status)) {
          {
            const std::lock_guard lock(mutex);
            refused_runs.insert(k);
          }
          ++submissions.refused;
          submissions.in_flight = false;
          std::this_thread::sleep_for(kBackOff);
        } else {
          submissions.failed(status, killed);
        }
        submissions.in_flight = false;
      }
    });
    std::thread uploader([&] {
      auto stub = connect(address);
      while (!stop) {
        int index;
        {
          const std::lock_guard lock(mutex);
          index = next_upload++;
        }
        grpc::ClientContext context;
        limit(context);
        v1::UploadResponse response;
        uploads.in_flight = true;
        ++uploads.started;
        v1::UploadMetadata metadata;
        metadata.set_case_name(kUploadPrefix + std::to_string(index));
        metadata.set_phase_deg(0);
        metadata.set_new_batch_kind(v1::BATCH_KIND_SINGLE);
        (*metadata.mutable_units())["eta.WG1"] = "m";
        bt::UploadChannel channel{"eta.WG1", 0.0, kDt, std::vector<double>(kUploadSamples)};
        for (int i = 0; i < kUploadSamples; ++i) channel.values[i] = upload_value(index, i);
        const auto status =
            bt::upload_measured_run(*stub, context, metadata, {channel}, response, kUploadChunk);
        if (!status.ok()) uploads.failed(status, killed);
        if (status.ok()) {
          const std::lock_guard lock(mutex);
          acknowledged_uploads[index] = response.run().id();
          ++uploads.acknowledged;
        }
        uploads.in_flight = false;
      }
    });

    // The freeze: the server stops wherever it is. The calls in flight now are cut off
    // inside the server (unless the answer was already on its way back).
    std::this_thread::sleep_for(std::chrono::milliseconds(freeze_after_ms(rng)));
    EXPECT_EQ(::kill(server->pid(), SIGSTOP), 0);
    totals.submissions_at_freeze += submissions.in_flight;
    totals.uploads_at_freeze += uploads.in_flight;
    // Answers already written before the freeze reach their client within moments; then
    // each client is (or soon is) in a call that the frozen server cannot answer. Wait until
    // both are, so that the kill cuts off one of each.
    std::this_thread::sleep_for(50ms);
    const auto deadline = Clock::now() + kWaitLimit;
    while (!(submissions.in_flight && uploads.in_flight) && Clock::now() < deadline) {
      std::this_thread::sleep_for(1ms);
    }
    EXPECT_TRUE(submissions.in_flight && uploads.in_flight)
        << "the clients never reached the frozen server";
    stop = true;  // each client ends with the call the kill cuts off
    killed = true;
    EXPECT_EQ(server->kill_now(), 128 + 9);
    submitter.join();
    uploader.join();
    for (const auto* track : {&submissions, &uploads}) {
      EXPECT_TRUE(track->failed_before_kill.empty())
          << track->failed_before_kill.size()
          << " calls failed before the kill, first: " << track->failed_before_kill.front();
    }
    EXPECT_GE(submissions.cut_off(), 1) << "no submission was cut off by this kill";
    EXPECT_GE(uploads.cut_off(), 1) << "no upload was cut off by this kill";
    totals.submissions_cut += submissions.cut_off();
    totals.submissions_refused += submissions.refused;
    totals.uploads_cut += uploads.cut_off();
    expect_sound_database();
  }

  // After the last restart: every stored run, page by page.
  auto server = start(cycles);
  auto stub = connect(server->address());
  std::vector<v1::Run> stored;
  std::string page_token;
  do {
    grpc::ClientContext context;
    limit(context);
    v1::ListRunsRequest request;
    request.set_page_size(1000);
    request.set_page_token(page_token);
    v1::ListRunsResponse response;
    ASSERT_TRUE(stub->ListRuns(&context, request, &response).ok());
    stored.insert(stored.end(), response.runs().begin(), response.runs().end());
    page_token = response.next_page_token();
  } while (!page_token.empty());

  std::map<int, std::int64_t> stored_runs, stored_uploads;  // k or index -> id
  int stored_cut_off = 0;
  for (const auto& listed : stored) {
    SCOPED_TRACE("run " + std::to_string(listed.id()) + " " + listed.case_name());
    const bool upload = listed.case_name().starts_with(kUploadPrefix);
    int key = -1;
    if (upload) {
      key = std::stoi(listed.case_name().substr(kUploadPrefix.size()));
      ASSERT_LT(key, next_upload) << "an upload nobody sent";
      EXPECT_TRUE(stored_uploads.emplace(key, listed.id()).second) << "stored twice";
    } else {
      ASSERT_EQ(listed.case_name(), "crash");
      const double amplitude =
          nlohmann::json::parse(listed.spec_json())["wave"]["focus_amplitude"].get<double>();
      key = key_of_amplitude(amplitude);
      ASSERT_GE(key, 0);
      ASSERT_EQ(amplitude, amplitude_of(key)) << "an amplitude nobody sent";
      ASSERT_LT(key, next_k) << "a submission nobody sent";
      EXPECT_FALSE(refused_runs.contains(key)) << "refused, yet stored";
      EXPECT_TRUE(stored_runs.emplace(key, listed.id()).second) << "stored twice";
    }
    const auto& acknowledged = upload ? acknowledged_uploads : acknowledged_runs;
    if (!acknowledged.contains(key)) ++stored_cut_off;

    // Ends SUCCEEDED: the queue left by the kills drains.
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 300s);
    v1::WatchRunRequest watch;
    watch.set_run_id(listed.id());
    auto reader = stub->WatchRun(&context, watch);
    v1::Run run, last;
    while (reader->Read(&run)) last = run;
    ASSERT_TRUE(reader->Finish().ok());
    ASSERT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << last.error();

    // Whole: every sample, as sent or as the engine computes it.
    grpc::ClientContext series_context;
    limit(series_context);
    v1::StreamSeriesRequest request;
    request.set_run_id(listed.id());
    request.mutable_selection()->add_channels("eta.WG1");
    auto series = stub->StreamSeries(&series_context, request);
    std::vector<double> values;
    v1::SeriesChunk chunk;
    while (series->Read(&chunk)) {
      values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    }
    ASSERT_TRUE(series->Finish().ok());
    if (upload) {
      ASSERT_EQ(values.size(), static_cast<std::size_t>(kUploadSamples));
      for (int i = 0; i < kUploadSamples; ++i) {
        ASSERT_EQ(values[i], upload_value(key, i)) << "sample " << i;
      }
    } else {
      ASSERT_EQ(values.size(), 201u);
      const double a = amplitude_of(key);
      for (std::size_t i = 0; i < values.size(); ++i) {
        const double theta = 2.0 * std::numbers::pi * static_cast<double>(i) * kDt;
        const double expected = a * std::cos(theta) + a * a * std::cos(2.0 * theta);
        ASSERT_NEAR(values[i], expected, 1e-15) << "sample " << i;
      }
    }
  }
  // Every acknowledged one is there, under the id it was acknowledged with.
  for (const auto& [k, id] : acknowledged_runs) {
    EXPECT_EQ(stored_runs.contains(k) ? stored_runs.at(k) : -1, id) << "submission " << k;
  }
  for (const auto& [index, id] : acknowledged_uploads) {
    EXPECT_EQ(stored_uploads.contains(index) ? stored_uploads.at(index) : -1, id)
        << "upload " << index;
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - began).count();
  std::cout << "crash safety: " << cycles << " kills in " << std::lround(seconds) << " s, "
            << acknowledged_runs.size() << " acknowledged submissions and "
            << acknowledged_uploads.size()
            << " acknowledged uploads, all intact; cut off: " << totals.submissions_cut
            << " submissions and " << totals.uploads_cut << " uploads ("
            << totals.submissions_at_freeze << " and " << totals.uploads_at_freeze
            << " calls were in flight at the freeze itself), " << stored_cut_off
            << " of the cut-off ones stored whole, none partly; " << totals.submissions_refused
            << " submissions refused at the queue limit, none stored\n";
  EXPECT_EQ(server->stop(), 0);
  expect_sound_database();
}

TEST_F(CrashSafety, KillNineDuringSubmissionsRunsAndUploadsLosesNothingAcknowledged) {
  run_kills(kCycles);
}

// The soak: CTest runs it as crash_safety_soak (label soak, not in the default run).
TEST_F(CrashSafety, DISABLED_Soak200KillsLoseNothingAcknowledged) { run_kills(kSoakCycles); }

}  // namespace
}  // namespace basintwin
