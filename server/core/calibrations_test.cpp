// The calibration jobs of the service core (calibrations.hpp) on a real store, with a fake
// CalibrationEngine whose "fit" is a few timed iterations: the life cycle to SUCCEEDED with
// the result, history, curves and floater stored and the floater saved; progress per
// iteration to watchers; cancel of a queued and of a running fit (CANCELLED within seconds);
// the time limit; a refused spec naming its field; a calibrated id that is taken; stored runs
// the spec names; the restart policy (an interrupted fit starts again).
#include "server/core/calibrations.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "server/core/service.hpp"
#include "server/core/test_doubles.hpp"
#include "server/executor/executor.hpp"
#include "tests/testing/temp_dir.hpp"
#include "tests/testing/wait.hpp"

namespace basintwin::server {
namespace {

using namespace std::chrono_literals;
using basintwin::testing::TempDirTest;
using basintwin::testing::wait_until;
using nlohmann::json;

// A spec {"name", "calibrated_id", "iterations", "iteration_ms", "run": ID?, "bad": FIELD?}.
class FakeEngine final : public CalibrationEngine {
 public:
  CalibrationSummary check(const std::string& spec_json,
                           const StoredRecords& records) const override {
    const json spec = json::parse(spec_json);
    if (spec.contains("bad")) {
      const std::string field = spec["bad"];
      throw SpecError(field + " = 1 is not allowed: a test's refusal", field);
    }
    if (spec.contains("run")) records.run_channels(spec["run"].get<std::int64_t>());
    CalibrationSummary s;
    s.name = spec.value("name", "fake");
    s.base_floater = "spar";
    s.calibrated_floater = spec.value("calibrated_id", "spar-cal");
    s.parameters = 1;
    s.targets = 1;
    s.cases = 1;
    s.max_iterations = spec.value("iterations", 3);
    return s;
  }
  CalibrationOutput run(const std::string& spec_json, const StoredRecords&,
                        const CalibrationJob& job) override {
    const json spec = json::parse(spec_json);
    ++started;
    const int n = spec.value("iterations", 3);
    const auto step = std::chrono::milliseconds(spec.value("iteration_ms", 20));
    json history = json::array();
    for (int i = 0; i <= n; ++i) {
      const auto until = std::chrono::steady_clock::now() + step;
      while (std::chrono::steady_clock::now() < until) {
        if (job.cancelled()) throw std::runtime_error("run cancelled");
        std::this_thread::sleep_for(1ms);
      }
      const json progress{{"iteration", i}, {"cost", 1.0 / (1 + i)}};
      history.push_back(progress);
      job.on_progress(progress, true);
    }
    CalibrationOutput out;
    out.message = "Function tolerance reached";
    out.result = {
        {"termination", "CONVERGENCE"}, {"final_cost", 1.0 / (1 + n)}, {"warnings", json::array()}};
    out.history = history;
    out.curves = json::array();
    out.floater = {{"id", spec.value("calibrated_id", "spar-cal")}};
    out.progress = history.back();
    return out;
  }
  std::optional<std::string> floater_definition(const std::string& id) const override {
    std::lock_guard lock(mutex);
    const auto it = saved.find(id);
    if (it == saved.end()) return std::nullopt;
    return it->second;
  }
  std::string floater_taken(const std::string& id) const override {
    if (id == "spar") return "a built-in floater";
    std::lock_guard lock(mutex);
    return saved.count(id) ? "a saved floater" : "";
  }
  void save_floater(const std::string& id, const json& definition) override {
    std::lock_guard lock(mutex);
    saved[id] = definition.dump();
  }
  mutable std::mutex mutex;
  std::map<std::string, std::string> saved;
  std::atomic<int> started{0};
};

class CalibrationsTest : public TempDirTest {
 protected:
  void open(CalibrationOptions options = {}) {
    core_ = std::make_unique<ServiceCore>(temp_path() / "data", engine_, analyzer_,
                                          local_executor_factory());
    core_->start();
    calibrations_ = std::make_unique<Calibrations>(*core_, fake_, options);
    calibrations_->start();
  }
  void close() {
    calibrations_.reset();
    core_.reset();
  }
  void TearDown() override { close(); }
  RunState state_of(std::int64_t id) { return calibrations_->get(id).state; }

  testing::SineEngine engine_;
  testing::HalfSumAnalyzer analyzer_;
  FakeEngine fake_;
  std::unique_ptr<ServiceCore> core_;
  std::unique_ptr<Calibrations> calibrations_;
};

TEST_F(CalibrationsTest, AFitRunsToSucceededWithEverythingStored) {
  open();
  std::mutex mutex;
  std::vector<json> seen;
  auto all = calibrations_->watch_all([&](const CalibrationRecord& r) {
    std::lock_guard lock(mutex);
    seen.push_back(json::parse(r.progress_json));
  });
  const auto c = calibrations_->submit(R"({"name":"fit","iterations":3})", "mine");
  EXPECT_EQ(c.state, RunState::kQueued);
  EXPECT_EQ(c.label, "mine");
  ASSERT_TRUE(wait_until([&] { return state_of(c.id) == RunState::kSucceeded; }));
  const auto done = calibrations_->get(c.id, true);
  EXPECT_EQ(done.attempts, 1);
  ASSERT_TRUE(done.result_json);
  EXPECT_EQ(json::parse(*done.result_json)["termination"], "CONVERGENCE");
  EXPECT_EQ(json::parse(*done.history_json).size(), 4u);
  EXPECT_EQ(json::parse(done.progress_json)["iteration"], 3);
  EXPECT_EQ(*fake_.floater_definition("spar-cal"), R"({"id":"spar-cal"})");
  std::lock_guard lock(mutex);
  int iterations = 0;
  for (const auto& p : seen) iterations += p.contains("iteration");
  EXPECT_GE(iterations, 4);  // every iteration reached the watchers
  EXPECT_EQ(calibrations_->list(std::nullopt, 0, "").calibrations.size(), 1u);
}

TEST_F(CalibrationsTest, CancelQueuedAndRunning) {
  open();
  const auto a =
      calibrations_->submit(R"({"calibrated_id":"a","iterations":1000,"iteration_ms":50})", "");
  const auto b = calibrations_->submit(R"({"calibrated_id":"b"})", "");
  ASSERT_TRUE(wait_until([&] { return state_of(a.id) == RunState::kRunning; }));
  EXPECT_EQ(state_of(b.id), RunState::kQueued);  // one at a time
  EXPECT_EQ(calibrations_->cancel(b.id).state, RunState::kCancelled);
  const auto t0 = std::chrono::steady_clock::now();
  calibrations_->cancel(a.id);
  ASSERT_TRUE(wait_until([&] { return state_of(a.id) == RunState::kCancelled; }));
  // "Within seconds" (calibrations.hpp): the fake checks its flag every millisecond; the
  // bound leaves room for a loaded machine.
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  EXPECT_NE(calibrations_->get(a.id).error.find("cancelled by a client"), std::string::npos);
  EXPECT_FALSE(fake_.floater_definition("a"));
  try {
    calibrations_->cancel(a.id);
    ADD_FAILURE() << "a second cancel was accepted";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFailedPrecondition);
  }
}

TEST_F(CalibrationsTest, TheTimeLimitFailsAFit) {
  CalibrationOptions options;
  options.time_limit_s = 0.2;
  open(options);
  const auto c = calibrations_->submit(R"({"iterations":1000,"iteration_ms":50})", "");
  ASSERT_TRUE(wait_until([&] { return is_terminal(state_of(c.id)); }));
  const auto done = calibrations_->get(c.id);
  EXPECT_EQ(done.state, RunState::kFailed);
  EXPECT_NE(done.error.find("time limit of 0.2 s"), std::string::npos) << done.error;
}

TEST_F(CalibrationsTest, RefusalsNameTheField) {
  open();
  auto code_field = [&](const std::string& spec) -> std::pair<ErrorCode, std::string> {
    try {
      calibrations_->submit(spec, "");
    } catch (const ServiceError& e) {
      return {e.code(), e.field() + " | " + e.what()};
    }
    return {ErrorCode::kInternal, "accepted"};
  };
  auto [code, text] = code_field(R"({"bad":"targets[0].channels"})");
  EXPECT_EQ(code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(text.substr(0, text.find(" | ")), "targets[0].channels") << text;
  std::tie(code, text) = code_field("not json");
  EXPECT_EQ(code, ErrorCode::kInvalidArgument);
  EXPECT_NE(text.find("spec_json"), std::string::npos) << text;
  std::tie(code, text) = code_field(R"({"calibrated_id":"spar"})");
  EXPECT_EQ(code, ErrorCode::kInvalidArgument);
  EXPECT_NE(text.find("calibrated_id"), std::string::npos) << text;
  EXPECT_NE(text.find("built-in"), std::string::npos) << text;
  // A stored run that does not exist.
  std::tie(code, text) = code_field(R"({"run":42})");
  EXPECT_EQ(code, ErrorCode::kNotFound) << text;
  // Two fits of one floater id.
  calibrations_->submit(R"({"calibrated_id":"x","iterations":1000,"iteration_ms":50})", "");
  std::tie(code, text) = code_field(R"({"calibrated_id":"x"})");
  EXPECT_EQ(code, ErrorCode::kInvalidArgument);
  EXPECT_NE(text.find("calibration 1"), std::string::npos) << text;
}

TEST_F(CalibrationsTest, AStoredRunIsReadable) {
  open();
  UploadRequest upload;
  upload.case_name = "decay";
  upload.channels.push_back({"heave", 0.0, 0.1, {0.1, 0.05, 0.0}});
  const auto uploaded = core_->upload_measured(upload);
  const auto c =
      calibrations_->submit(json{{"run", uploaded.run.id}, {"iterations", 1}}.dump(), "");
  ASSERT_TRUE(wait_until([&] { return state_of(c.id) == RunState::kSucceeded; }));
}

TEST_F(CalibrationsTest, AnInterruptedFitStartsAgain) {
  open();
  const auto c = calibrations_->submit(R"({"iterations":1000,"iteration_ms":50})", "");
  // RUNNING is stored before the engine is called: wait for the engine's start too.
  ASSERT_TRUE(
      wait_until([&] { return state_of(c.id) == RunState::kRunning && fake_.started == 1; }));
  // A drain stops it and queues it again.
  close();
  {
    Store store(temp_path() / "data");
    CalibrationStore rows(store);
    EXPECT_EQ(rows.get(c.id)->state, RunState::kQueued);
    // As a crash would leave it: RUNNING.
    ASSERT_TRUE(rows.mark_running(c.id));
  }
  open();
  ASSERT_TRUE(
      wait_until([&] { return state_of(c.id) == RunState::kRunning && fake_.started == 2; }));
  EXPECT_EQ(calibrations_->get(c.id).attempts, 2);  // the drain's start does not count
}

}  // namespace
}  // namespace basintwin::server
