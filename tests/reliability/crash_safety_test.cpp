// Crash safety (issue 9): the server test bed (the real serve code over the deterministic
// sine engine of server/core/test_doubles.hpp) is killed with SIGKILL at random moments while
// one client thread submits runs and another uploads measured records, then restarted on the
// same data directory, several times over. Afterwards:
//   - every acknowledged submission and upload is in the database and ends SUCCEEDED;
//   - every simulated run's series equals the engine's closed form
//     (eta = A cos(theta) + A^2 cos(2 theta), theta = 2 pi t / Tp) and every upload reads
//     back bit for bit as sent (the store verifies each channel's checksum on read as well);
//   - PRAGMA integrity_check is "ok" after every kill and at the end.
// The kill times come from a fixed seed, so a failure replays with the same schedule (the
// exact interleaving still depends on the machine's timing).
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <random>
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

constexpr unsigned kSeed = 20261213;
constexpr int kCycles = 6;
constexpr auto kCallLimit = 20s;  // bounds every call; a killed server fails them at once
constexpr double kDt = 0.01;
constexpr int kUploadSamples = 1500;
// Per cycle at most, so that the restart's backlog (0.1 s per run on 2 workers) stays bounded.
constexpr int kMaxRunsPerCycle = 60;
constexpr int kMaxUploadsPerCycle = 40;

struct Acknowledged {
  std::int64_t run_id = 0;
  bool upload = false;
  double amplitude = 0.0;  // simulated runs
  int upload_index = 0;    // uploads: the values are a function of it
};

double upload_value(int index, int i) {
  // Distinct per upload and per sample, and not representable in short decimal form, so a
  // truncated or mixed-up record cannot match by accident.
  return std::sin(0.001 * (i + 1) * (index + 1)) / 3.0 + index;
}

std::string sine_spec(double amplitude) {
  // 201 steps of 0.5 ms wall time each: about 0.1 s per run, so kills land in running runs.
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", amplitude);
  return std::string(R"({"name":"crash","wave":{"type":"focused","focus_amplitude":)") + buf +
         R"(,"tp":1.0},"duration":2.0,"dt":0.01,"step_sleep_us":500})";
}

std::unique_ptr<v1::Runs::Stub> connect(const std::string& address) {
  return v1::Runs::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
}

void limit(grpc::ClientContext& context) {
  context.set_deadline(std::chrono::system_clock::now() + kCallLimit);
}

class CrashSafety : public testing::TempDirTest {
 protected:
  std::unique_ptr<testing::ServerProcess> start(int cycle) {
    return std::make_unique<testing::ServerProcess>(
        testing::project_binary("basintwin-server-testbed"),
        std::vector<std::string>{"serve", "--data-dir", (temp_path() / "data").string(),
                                 "--grpc-listen", "127.0.0.1:{port}", "--workers", "2",
                                 "--grace", "0.5"},
        temp_path() / ("server-" + std::to_string(cycle) + ".log"));
  }
  void expect_sound_database() {
    server::sqlite::Connection raw(temp_path() / "data" / server::kDatabaseFileName);
    EXPECT_EQ(raw.query_text("PRAGMA integrity_check"), "ok");
  }
};

TEST_F(CrashSafety, KillNineDuringSubmissionsRunsAndUploadsLosesNothingAcknowledged) {
  std::filesystem::create_directories(temp_path() / "data");
  std::mt19937 rng(kSeed);
  std::uniform_int_distribution<int> kill_after_ms(150, 900);
  std::vector<Acknowledged> acknowledged;
  std::mutex mutex;
  int next_amplitude = 0, next_upload = 0;

  for (int cycle = 0; cycle < kCycles; ++cycle) {
    auto server = start(cycle);
    const std::string address = server->address();
    std::atomic<bool> stop{false};
    std::thread submitter([&] {
      auto stub = connect(address);
      for (int started = 0; !stop && started < kMaxRunsPerCycle; ++started) {
        int k;
        {
          const std::lock_guard lock(mutex);
          k = next_amplitude++;
        }
        const double amplitude = 0.01 + 1e-4 * k;
        grpc::ClientContext context;
        limit(context);
        v1::SubmitRunRequest request;
        request.set_spec_json(sine_spec(amplitude));
        request.set_fresh(true);
        v1::SubmitResponse response;
        if (stub->SubmitRun(&context, request, &response).ok()) {
          const std::lock_guard lock(mutex);
          acknowledged.push_back({response.runs(0).id(), false, amplitude, 0});
        }
      }
    });
    std::thread uploader([&] {
      auto stub = connect(address);
      for (int started = 0; !stop && started < kMaxUploadsPerCycle; ++started) {
        int index;
        {
          const std::lock_guard lock(mutex);
          index = next_upload++;
        }
        grpc::ClientContext context;
        limit(context);
        v1::UploadResponse response;
        auto writer = stub->UploadMeasuredRun(&context, &response);
        v1::UploadChunk head;
        auto* metadata = head.mutable_metadata();
        metadata->set_case_name("crash-upload-" + std::to_string(index));
        metadata->set_phase_deg(0);
        metadata->set_new_batch_kind(v1::BATCH_KIND_SINGLE);
        auto* channel = metadata->add_channels();
        channel->set_name("eta.WG1");
        channel->set_dt_s(kDt);
        (*metadata->mutable_units())["eta.WG1"] = "m";
        bool sent = writer->Write(head);
        for (int first = 0; sent && first < kUploadSamples; first += 250) {
          v1::UploadChunk data;
          data.mutable_data()->set_channel("eta.WG1");
          for (int i = first; i < first + 250; ++i) {
            data.mutable_data()->add_values(upload_value(index, i));
          }
          sent = writer->Write(data);
        }
        writer->WritesDone();
        if (writer->Finish().ok()) {
          const std::lock_guard lock(mutex);
          acknowledged.push_back({response.run().id(), true, 0.0, index});
        }
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(kill_after_ms(rng)));
    EXPECT_EQ(server->kill_now(), 128 + 9);
    stop = true;
    submitter.join();
    uploader.join();
    expect_sound_database();
  }

  auto server = start(kCycles);
  auto stub = connect(server->address());
  std::size_t uploads = 0;
  for (const auto& a : acknowledged) {
    SCOPED_TRACE("run " + std::to_string(a.run_id) + (a.upload ? " (upload)" : ""));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + 120s);
    v1::WatchRunRequest watch;
    watch.set_run_id(a.run_id);
    auto reader = stub->WatchRun(&context, watch);
    v1::Run run, last;
    while (reader->Read(&run)) last = run;
    ASSERT_TRUE(reader->Finish().ok());
    ASSERT_EQ(last.state(), v1::RUN_STATE_SUCCEEDED) << last.error();

    grpc::ClientContext series_context;
    limit(series_context);
    v1::StreamSeriesRequest request;
    request.set_run_id(a.run_id);
    request.mutable_selection()->add_channels("eta.WG1");
    auto series = stub->StreamSeries(&series_context, request);
    std::vector<double> values;
    v1::SeriesChunk chunk;
    while (series->Read(&chunk)) values.insert(values.end(), chunk.values().begin(), chunk.values().end());
    ASSERT_TRUE(series->Finish().ok());
    if (a.upload) {
      ++uploads;
      ASSERT_EQ(values.size(), static_cast<std::size_t>(kUploadSamples));
      for (int i = 0; i < kUploadSamples; ++i) {
        ASSERT_EQ(values[i], upload_value(a.upload_index, i)) << "sample " << i;
      }
    } else {
      ASSERT_EQ(values.size(), 201u);
      for (std::size_t i = 0; i < values.size(); ++i) {
        const double theta = 2.0 * std::numbers::pi * static_cast<double>(i) * kDt;
        const double expected =
            a.amplitude * std::cos(theta) + a.amplitude * a.amplitude * std::cos(2.0 * theta);
        ASSERT_NEAR(values[i], expected, 1e-15) << "sample " << i;
      }
    }
  }
  // The schedule must have exercised both kinds of submission and several kills.
  EXPECT_GE(uploads, 3u);
  EXPECT_GE(acknowledged.size() - uploads, 10u);
  std::cout << "crash safety: " << kCycles << " kills, " << acknowledged.size()
            << " acknowledged submissions (" << uploads << " uploads), all intact\n";
  EXPECT_EQ(server->stop(), 0);
  expect_sound_database();
}

}  // namespace
}  // namespace basintwin
