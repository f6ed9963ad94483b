// The service core with no network, on a real store, with the deterministic SineEngine and
// HalfSumAnalyzer (test_doubles.hpp): submissions, phase twins, sweeps, result reuse,
// automatic decomposition, errors by code, cancellation, watch, uploads, paging, and
// recovery at start-up.
#include "server/core/service.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <thread>

#include "server/core/spec.hpp"
#include "server/core/test_doubles.hpp"
#include "server/executor/executor.hpp"
#include "tests/testing/closeness.hpp"
#include "tests/testing/temp_dir.hpp"
#include "tests/testing/wait.hpp"

namespace basintwin::server {
namespace {

using namespace std::chrono_literals;
using basintwin::testing::TempDirTest;
using basintwin::testing::wait_until;
using nlohmann::json;
using testing::HalfSumAnalyzer;
using testing::SineEngine;

// The half-sum of SineEngine's crest and trough records recovers A cos(w t) exactly but for
// rounding in cos() of arguments up to ~13 rad and in the sums: a few ulp of 0.05 m.
constexpr double kSeparationToleranceM = 1e-14;

template <typename F>
ServiceError error_of(F&& call) {
  try {
    call();
  } catch (const ServiceError& e) {
    return e;
  }
  return ServiceError(ErrorCode::kInternal, "no error was raised");
}

#define EXPECT_SERVICE_ERROR(call, expected_code, fragment)                         \
  do {                                                                              \
    const ServiceError error_ = error_of([&] { (void)(call); });                    \
    EXPECT_EQ(to_string(error_.code()), to_string(expected_code)) << error_.what(); \
    EXPECT_NE(std::string(error_.what()).find(fragment), std::string::npos)         \
        << "message: " << error_.what();                                            \
  } while (0)

std::string f11(double amplitude = 0.05, const std::string& extra = "") {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":2.0,"dt":0.01)" + extra + "}";
}

class ServiceTest : public TempDirTest {
 protected:
  std::unique_ptr<ServiceCore> make_core(ServiceOptions options = {}) {
    return std::make_unique<ServiceCore>(temp_path() / "data", engine_, analyzer_,
                                         local_executor_factory(), options);
  }
  void SetUp() override {
    core_ = make_core();
    core_->start();
  }
  BatchRecord wait_for_batch(ServiceCore& core, std::int64_t id) {
    EXPECT_TRUE(wait_until([&] { return is_terminal(core.get_batch(id).state); }))
        << "batch " << id << " never finished";
    return core.get_batch(id);
  }

  SineEngine engine_;
  HalfSumAnalyzer analyzer_;
  std::unique_ptr<ServiceCore> core_;
};

TEST_F(ServiceTest, SingleRunSucceedsAndItsChannelReadsWithWindowAndDecimation) {
  const auto submitted = core_->submit_run({.spec_json = f11()});
  ASSERT_EQ(submitted.runs.size(), 1u);
  EXPECT_EQ(submitted.runs[0].state, RunState::kQueued);
  EXPECT_EQ(submitted.runs[0].spec_hash, sha256_hex(submitted.runs[0].spec_json));
  EXPECT_EQ(wait_for_batch(*core_, submitted.batch.id).state, RunState::kSucceeded);
  const auto id = submitted.runs[0].id;
  const auto channels = core_->run_channels(id);
  ASSERT_EQ(channels.size(), 1u);
  EXPECT_EQ(channels[0].sample_count, 201);

  const auto full = core_->read_run_channel(id, "eta.WG1");
  // Window [0.5, 1.0] s at dt = 0.01 s holds samples 50..100; every 10th gives 6 of them.
  const auto part = core_->read_run_channel(id, "eta.WG1",
                                            {.start_time = 0.5, .end_time = 1.0, .decimation = 10});
  ASSERT_EQ(part.values.size(), 6u);
  EXPECT_DOUBLE_EQ(part.start_time, 0.5);
  EXPECT_DOUBLE_EQ(part.dt, 0.1);
  for (std::size_t i = 0; i < part.values.size(); ++i) {
    EXPECT_EQ(part.values[i], full.values[50 + 10 * i]);
  }
  EXPECT_SERVICE_ERROR(core_->read_run_channel(id, "surge"), ErrorCode::kNotFound,
                       "channel = 'surge'");
  EXPECT_SERVICE_ERROR(core_->read_run_channel(id, "eta.WG1", {.decimation = 0}),
                       ErrorCode::kInvalidArgument, "decimation = 0");
  // The record spans [0, 2] s: a window past its end, or before its start, or between two
  // samples holds nothing and is refused naming the record's span (it used to answer an
  // empty channel, which the CLI wrote as a header-only CSV with exit 0).
  EXPECT_SERVICE_ERROR(
      core_->read_run_channel(id, "eta.WG1", {.start_time = 100.0, .end_time = 200.0}),
      ErrorCode::kInvalidArgument, "start_time = 100: the window [100, 200] s holds no sample");
  EXPECT_SERVICE_ERROR(core_->read_run_channel(id, "eta.WG1", {.start_time = 100.0}),
                       ErrorCode::kInvalidArgument, "which has samples from 0 to 2 s every 0.01 s");
  EXPECT_SERVICE_ERROR(core_->read_run_channel(id, "eta.WG1", {.end_time = -1.0}),
                       ErrorCode::kInvalidArgument, "end_time = -1: the window [start, -1] s");
  EXPECT_SERVICE_ERROR(
      core_->read_run_channel(id, "eta.WG1", {.start_time = 0.501, .end_time = 0.509}),
      ErrorCode::kInvalidArgument, "end_time = 0.509");
  // A window that overlaps the record's end keeps what it holds.
  EXPECT_EQ(
      core_->read_run_channel(id, "eta.WG1", {.start_time = 1.5, .end_time = 200.0}).values.size(),
      51u);
}

TEST_F(ServiceTest, RunsOfABatchThatDoesNotExistAreNotFoundNotAnEmptyList) {
  const auto submitted = core_->submit_run({.spec_json = f11()});
  EXPECT_EQ(core_->list_runs({.filter = {.batch_id = submitted.batch.id}}).runs.size(), 1u);
  EXPECT_SERVICE_ERROR(core_->list_runs({.filter = {.batch_id = 99}}), ErrorCode::kNotFound,
                       "batch_id = 99: no batch with that id");
  wait_for_batch(*core_, submitted.batch.id);
}

TEST_F(ServiceTest, PairMakesPhaseTwinsAndStoresTheirDecomposition) {
  constexpr double kAmplitude = 0.05;
  const auto submitted = core_->submit_pair({.base_specs_json = {f11(kAmplitude)}});
  EXPECT_EQ(submitted.batch.kind, BatchKind::kPair);
  ASSERT_EQ(submitted.runs.size(), 2u);
  EXPECT_EQ(submitted.runs[0].phase_deg, 0.0);
  EXPECT_EQ(submitted.runs[1].phase_deg, 180.0);
  // The twins differ only by the phase field.
  json crest = json::parse(submitted.runs[0].spec_json);
  json trough = json::parse(submitted.runs[1].spec_json);
  EXPECT_EQ(trough["wave"]["phase_deg"], 180);
  trough["wave"]["phase_deg"] = 0;
  EXPECT_EQ(crest, trough);

  const auto batch = wait_for_batch(*core_, submitted.batch.id);
  ASSERT_EQ(batch.state, RunState::kSucceeded);
  const auto decomposition = core_->get_decomposition(batch.id, 0);
  EXPECT_EQ(decomposition.run_ids, batch.run_ids);
  EXPECT_EQ(decomposition.analyzer_version, "half-sum-1");
  const auto summary = json::parse(decomposition.summary_json);
  EXPECT_CLOSE(summary["eta.WG1"]["odd_peak"].get<double>(), kAmplitude, 1e-12, 1e-15);

  // odd = A cos(w t), even = A^2 cos(2 w t), by construction of SineEngine.
  const auto odd = core_->read_decomposition_part(batch.id, 0, "eta.WG1.odd");
  const auto even = core_->read_decomposition_part(batch.id, 0, "eta.WG1.even");
  ASSERT_EQ(odd.values.size(), 201u);
  for (std::size_t i = 0; i < odd.values.size(); ++i) {
    const double theta = 2.0 * std::numbers::pi * static_cast<double>(i) * 0.01;
    ASSERT_NEAR(odd.values[i], kAmplitude * std::cos(theta), kSeparationToleranceM) << i;
    ASSERT_NEAR(even.values[i], kAmplitude * kAmplitude * std::cos(2 * theta),
                kSeparationToleranceM)
        << i;
  }
  EXPECT_EQ(analyzer_.calls.load(), 1);
}

TEST_F(ServiceTest, FourPhaseSetHasFourTwinsAndAnAnalyzerFailureIsReported) {
  const auto submitted =
      core_->submit_pair({.base_specs_json = {f11()}, .phases_deg = {270, 0, 180, 90}});
  EXPECT_EQ(submitted.batch.kind, BatchKind::kFourPhase);
  ASSERT_EQ(submitted.runs.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(submitted.runs[i].phase_deg, 90.0 * i);
  // HalfSumAnalyzer refuses four-phase sets: the batch fails and says why.
  EXPECT_EQ(wait_for_batch(*core_, submitted.batch.id).state, RunState::kFailed);
  EXPECT_SERVICE_ERROR(core_->get_decomposition(submitted.batch.id, 0),
                       ErrorCode::kFailedPrecondition, "[0, 180] pairs only");
}

TEST_F(ServiceTest, SweepExpandsTheCartesianProductIntoPairs) {
  const auto submitted = core_->submit_sweep(
      {.base_spec_json = f11(0.04), .steepness_scales = {1.0, 2.0}, .tp_s = {1.0, 1.5}});
  EXPECT_EQ(submitted.batch.kind, BatchKind::kSweep);
  EXPECT_EQ(submitted.batch.group_count, 4);
  ASSERT_EQ(submitted.runs.size(), 8u);
  std::set<std::pair<double, double>> combinations;
  for (const auto& run : submitted.runs) {
    const json spec = json::parse(run.spec_json);
    combinations.insert(
        {spec["wave"]["focus_amplitude"].get<double>(), spec["wave"]["tp"].get<double>()});
    EXPECT_TRUE(run.case_name.starts_with("F11[steepness_scale=")) << run.case_name;
  }
  EXPECT_EQ(combinations, (std::set<std::pair<double, double>>{
                              {0.04, 1.0}, {0.04, 1.5}, {0.08, 1.0}, {0.08, 1.5}}));
  const auto batch = wait_for_batch(*core_, submitted.batch.id);
  EXPECT_EQ(batch.state, RunState::kSucceeded);
  for (int group = 0; group < 4; ++group) {
    EXPECT_EQ(core_->get_decomposition(batch.id, group).state, DecompositionState::kSucceeded);
  }
  EXPECT_SERVICE_ERROR(core_->submit_sweep({.base_spec_json = f11()}), ErrorCode::kInvalidArgument,
                       "at least one value");
  EXPECT_SERVICE_ERROR(core_->submit_sweep({.base_spec_json = f11(), .spreading_deg = {0, 120}}),
                       ErrorCode::kInvalidArgument,
                       "spreading_deg[1] = 120: a spreading angle must be in [0, 90) deg");
}

TEST_F(ServiceTest, IdenticalSpecIsAnsweredFromStorageUnlessFresh) {
  const auto first = core_->submit_run({.spec_json = f11()});
  wait_for_batch(*core_, first.batch.id);
  EXPECT_EQ(engine_.runs_started.load(), 1);
  // Same spec written differently (key order, 1.0 vs 1): same canonical text, reused.
  const auto again = core_->submit_run(
      {.spec_json =
           R"({"wave":{"tp":1,"focus_amplitude":0.05,"type":"focused"},"dt":0.01,"duration":2,"name":"F11"})"});
  EXPECT_EQ(again.reused_runs, 1);
  EXPECT_EQ(again.runs[0].state, RunState::kSucceeded);
  EXPECT_EQ(again.runs[0].reused_from, first.runs[0].id);
  EXPECT_EQ(core_->read_run_channel(again.runs[0].id, "eta.WG1").values,
            core_->read_run_channel(first.runs[0].id, "eta.WG1").values);
  const auto fresh = core_->submit_run({.spec_json = f11(), .fresh = true});
  EXPECT_EQ(fresh.reused_runs, 0);
  wait_for_batch(*core_, fresh.batch.id);
  EXPECT_EQ(engine_.runs_started.load(), 2);

  // A pair whose crest twin matches the stored run reuses it and runs only the trough.
  const auto pair = core_->submit_pair({.base_specs_json = {f11()}});
  EXPECT_EQ(pair.reused_runs, 1) << "phase 0 explicitly set is the same spec? "
                                 << pair.runs[0].spec_json;
}

TEST_F(ServiceTest, ANewEngineVersionDoesNotReuseOldResults) {
  const auto first = core_->submit_run({.spec_json = f11()});
  wait_for_batch(*core_, first.batch.id);
  core_.reset();
  SineEngine newer("sine-2");
  ServiceCore core(temp_path() / "data", newer, analyzer_, local_executor_factory());
  core.start();
  const auto again = core.submit_run({.spec_json = f11()});
  EXPECT_EQ(again.reused_runs, 0);
  EXPECT_EQ(again.runs[0].engine_version, "sine-2");
}

TEST_F(ServiceTest, BadRequestsAreInvalidArgumentNamingTheField) {
  EXPECT_SERVICE_ERROR(core_->submit_run({.spec_json = "{oops"}), ErrorCode::kInvalidArgument,
                       "spec_json = ");
  EXPECT_SERVICE_ERROR(core_->submit_run({.spec_json = f11(-0.1)}), ErrorCode::kInvalidArgument,
                       "wave.focus_amplitude = -0.1");
  EXPECT_SERVICE_ERROR(core_->submit_run({.spec_json = R"({"wave":{"phase_deg":360}})"}),
                       ErrorCode::kInvalidArgument, "wave.phase_deg = 360");
  EXPECT_SERVICE_ERROR(core_->submit_pair({.base_specs_json = {f11(), "[]"}}),
                       ErrorCode::kInvalidArgument, "base_specs_json[1] = ");
  EXPECT_SERVICE_ERROR(core_->submit_pair({.base_specs_json = {f11()}, .phases_deg = {0, 90}}),
                       ErrorCode::kInvalidArgument, "phases_deg = [0, 90]");
  EXPECT_SERVICE_ERROR(core_->list_runs({.page_token = "zz"}), ErrorCode::kInvalidArgument,
                       "page_token = 'zz'");
  EXPECT_SERVICE_ERROR(core_->list_runs({.page_size = 5000}), ErrorCode::kInvalidArgument,
                       "page_size = 5000");
  EXPECT_EQ(core_->list_runs({}).runs.size(), 0u) << "a refused submission wrote something";
}

TEST_F(ServiceTest, UnknownIdsAreNotFound) {
  EXPECT_SERVICE_ERROR(core_->get_run(999), ErrorCode::kNotFound, "no run with id 999");
  EXPECT_SERVICE_ERROR(core_->get_batch(7), ErrorCode::kNotFound, "no batch with id 7");
  EXPECT_SERVICE_ERROR(core_->cancel_run(5), ErrorCode::kNotFound, "no run with id 5");
  EXPECT_SERVICE_ERROR(core_->watch_run(5, [](const RunRecord&) {}), ErrorCode::kNotFound, "id 5");
  EXPECT_SERVICE_ERROR(core_->get_decomposition(3, 0), ErrorCode::kNotFound, "no batch");
}

TEST_F(ServiceTest, IncompletePairAndUnfinishedRunAreFailedPrecondition) {
  const auto submitted = core_->submit_pair({.base_specs_json = {f11(0.05, R"(,"block":true)")}});
  const auto crest = submitted.runs[0].id;
  ASSERT_TRUE(wait_until([&] { return core_->get_run(crest).state == RunState::kRunning; }));
  EXPECT_SERVICE_ERROR(core_->get_decomposition(submitted.batch.id, 0),
                       ErrorCode::kFailedPrecondition,
                       "is incomplete: run " + std::to_string(crest) + " (phase 0) is RUNNING");
  EXPECT_SERVICE_ERROR(core_->run_channels(crest), ErrorCode::kFailedPrecondition,
                       "is RUNNING; its channels exist once it has SUCCEEDED");
  EXPECT_SERVICE_ERROR(core_->get_decomposition(submitted.batch.id, 4), ErrorCode::kInvalidArgument,
                       "group_index = 4");
  core_->cancel_batch(submitted.batch.id);
  EXPECT_EQ(wait_for_batch(*core_, submitted.batch.id).state, RunState::kCancelled);
}

TEST_F(ServiceTest, AFullQueueIsResourceExhaustedAndWritesNothing) {
  core_.reset();
  auto core = make_core({.max_queued_runs = 3});  // not started: nothing leaves the queue
  core->submit_pair({.base_specs_json = {f11()}});
  EXPECT_SERVICE_ERROR(core->submit_pair({.base_specs_json = {f11(0.06)}}),
                       ErrorCode::kResourceExhausted, "the queue is full: 2 runs are QUEUED");
  EXPECT_EQ(core->list_runs({}).runs.size(), 2u);
  EXPECT_EQ(core->list_batches({}).batches.size(), 1u);
  core->submit_run({.spec_json = f11(0.07)});
  EXPECT_SERVICE_ERROR(core->submit_run({.spec_json = f11(0.08)}), ErrorCode::kResourceExhausted,
                       "limit is 3");
}

TEST_F(ServiceTest, ARunOverTheAdmissionBudgetIsRefusedNamingTheEnginesField) {
  // f11() records duration / dt + 1 = 201 samples (SineEngine::estimate).
  core_.reset();
  ServiceOptions options;
  options.max_run_samples = 200;
  auto core = make_core(options);
  core->start();
  const auto error = error_of([&] { core->submit_run({.spec_json = f11()}); });
  EXPECT_EQ(to_string(error.code()), to_string(ErrorCode::kInvalidArgument)) << error.what();
  EXPECT_EQ(error.field(), "duration");
  EXPECT_NE(std::string(error.what()).find("201 samples"), std::string::npos) << error.what();
  EXPECT_NE(std::string(error.what()).find("--max-run-samples"), std::string::npos);
  // Sweeps and pairs go through the same check; nothing was stored.
  EXPECT_SERVICE_ERROR(core->submit_pair({.base_specs_json = {f11()}, .phases_deg = {0, 180}}),
                       ErrorCode::kInvalidArgument, "--max-run-samples");
  EXPECT_TRUE(core->list_runs({}).runs.empty());
  core.reset();
  options.max_run_samples = 1000;
  options.max_run_bytes = 1000.0;  // 201 x 8 B = 1608 B
  auto bytes_core = make_core(options);
  EXPECT_SERVICE_ERROR(bytes_core->submit_run({.spec_json = f11()}), ErrorCode::kInvalidArgument,
                       "--max-run-bytes");
  bytes_core.reset();
  options.max_run_bytes = 2000.0;
  auto admitting = make_core(options);
  admitting->start();
  EXPECT_EQ(admitting->submit_run({.spec_json = f11()}).runs.size(), 1u);
}

TEST_F(ServiceTest, CancelStopsARunningRunAndRefusesAFinishedOne) {
  const auto submitted = core_->submit_run({.spec_json = f11(0.05, R"(,"block":true)")});
  const auto id = submitted.runs[0].id;
  ASSERT_TRUE(wait_until([&] { return core_->get_run(id).state == RunState::kRunning; }));
  EXPECT_EQ(core_->cancel_run(id).state, RunState::kCancelled);
  EXPECT_EQ(wait_for_batch(*core_, submitted.batch.id).state, RunState::kCancelled);
  // The worker is free again: a new run completes.
  const auto next = core_->submit_run({.spec_json = f11(0.02)});
  EXPECT_EQ(wait_for_batch(*core_, next.batch.id).state, RunState::kSucceeded);
  EXPECT_SERVICE_ERROR(core_->cancel_run(next.runs[0].id), ErrorCode::kFailedPrecondition,
                       "is SUCCEEDED; only QUEUED or RUNNING runs can be cancelled");
}

TEST_F(ServiceTest, WatchSeesTheCurrentStateThenEveryChangeInOrder) {
  core_.reset();
  auto core = make_core();  // not started yet, so the run is still QUEUED when watched
  const auto submitted =
      core->submit_pair({.base_specs_json = {f11(0.05, R"(,"step_sleep_us":500)")}});
  std::mutex mutex;
  std::vector<RunRecord> run_events;
  std::vector<BatchRecord> batch_events;
  auto run_watch = core->watch_run(submitted.runs[0].id, [&](const RunRecord& run) {
    std::lock_guard lock(mutex);
    run_events.push_back(run);
  });
  auto batch_watch = core->watch_batch(submitted.batch.id, [&](const BatchRecord& batch) {
    std::lock_guard lock(mutex);
    batch_events.push_back(batch);
  });
  core->start();
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard lock(mutex);
    return !batch_events.empty() && batch_events.back().state == RunState::kSucceeded;
  }));
  run_watch.reset();
  batch_watch.reset();
  std::lock_guard lock(mutex);
  ASSERT_GE(run_events.size(), 3u);
  EXPECT_EQ(run_events.front().state, RunState::kQueued);
  EXPECT_EQ(run_events.back().state, RunState::kSucceeded);
  for (std::size_t i = 1; i < run_events.size(); ++i) {
    EXPECT_GE(run_events[i].progress, run_events[i - 1].progress) << "out of order at " << i;
  }
  for (std::size_t i = 1; i < batch_events.size(); ++i) {
    EXPECT_GE(batch_events[i].progress, batch_events[i - 1].progress) << "out of order at " << i;
  }
  const std::size_t seen = run_events.size();
  core->submit_run({.spec_json = f11(0.03)});
  EXPECT_EQ(run_events.size(), seen) << "a callback after the subscription ended";
}

Channel measured_eta(double amplitude, double psi_deg) {
  const double psi = psi_deg * std::numbers::pi / 180.0;
  Channel channel{"eta.WG1", 0.0, 0.01, {}};
  for (int i = 0; i <= 200; ++i) {
    const double theta = 2.0 * std::numbers::pi * i * 0.01 - psi;
    channel.values.push_back(amplitude * std::cos(theta) +
                             amplitude * amplitude * std::cos(2 * theta));
  }
  return channel;
}

TEST_F(ServiceTest, MeasuredUploadsPairAndDecomposeLikeSimulations) {
  const auto crest = core_->upload_measured({.case_name = "F11-basin",
                                             .phase_deg = 0,
                                             .new_batch_kind = BatchKind::kPair,
                                             .metadata_json = R"({"units":{"eta.WG1":"m"}})",
                                             .channels = {measured_eta(0.05, 0)}});
  EXPECT_EQ(crest.run.source, RunSource::kMeasured);
  EXPECT_EQ(crest.run.state, RunState::kSucceeded);
  EXPECT_EQ(crest.batch.state, RunState::kRunning) << "waiting for the trough upload";
  EXPECT_SERVICE_ERROR(core_->get_decomposition(crest.batch.id, 0), ErrorCode::kFailedPrecondition,
                       "1 member(s) not uploaded yet");
  EXPECT_SERVICE_ERROR(core_->upload_measured({.case_name = "F11-basin",
                                               .phase_deg = 0,
                                               .batch_id = crest.batch.id,
                                               .channels = {measured_eta(0.05, 0)}}),
                       ErrorCode::kFailedPrecondition, "already has a run at phase 0");
  EXPECT_SERVICE_ERROR(core_->upload_measured({.case_name = "F11-basin",
                                               .phase_deg = 90,
                                               .batch_id = crest.batch.id,
                                               .channels = {measured_eta(0.05, 90)}}),
                       ErrorCode::kInvalidArgument, "phase_deg = 90: batch");
  core_->upload_measured({.case_name = "F11-basin",
                          .phase_deg = 180,
                          .batch_id = crest.batch.id,
                          .channels = {measured_eta(0.05, 180)}});
  EXPECT_EQ(wait_for_batch(*core_, crest.batch.id).state, RunState::kSucceeded);
  const auto odd = core_->read_decomposition_part(crest.batch.id, 0, "eta.WG1.odd");
  EXPECT_NEAR(odd.values[0], 0.05, kSeparationToleranceM);
}

TEST_F(ServiceTest, BadAndOversizedUploadsAreRefused) {
  Channel bad = measured_eta(0.05, 0);
  bad.values[3] = std::nan("");
  EXPECT_SERVICE_ERROR(core_->upload_measured({.case_name = "x", .channels = {bad}}),
                       ErrorCode::kInvalidArgument, "channels[0].values[3] = nan");
  EXPECT_SERVICE_ERROR(core_->upload_measured({.case_name = "x",
                                               .phase_deg = 90,
                                               .new_batch_kind = BatchKind::kPair,
                                               .channels = {measured_eta(0.05, 90)}}),
                       ErrorCode::kInvalidArgument,
                       "phase_deg = 90: a pair batch takes phases [0, 180]");
  Channel twice = measured_eta(0.05, 0);
  EXPECT_SERVICE_ERROR(core_->upload_measured({.case_name = "x", .channels = {twice, twice}}),
                       ErrorCode::kInvalidArgument, "channels[1].name = 'eta.WG1': appears twice");
  core_.reset();
  auto core = make_core({.max_upload_samples = 100});
  EXPECT_SERVICE_ERROR(core->upload_measured({.case_name = "x", .channels = {measured_eta(1, 0)}}),
                       ErrorCode::kResourceExhausted, "201 samples");
  EXPECT_EQ(core->list_runs({}).runs.size(), 0u);
}

TEST_F(ServiceTest, ListingPagesThroughEveryRunOnce) {
  for (int i = 0; i < 5; ++i) core_->submit_run({.spec_json = f11(0.01 * (i + 1))});
  std::vector<std::int64_t> seen;
  std::string token;
  int pages = 0;
  do {
    const auto page = core_->list_runs({.page_size = 2, .page_token = token});
    for (const auto& run : page.runs) seen.push_back(run.id);
    token = page.next_page_token;
    ++pages;
  } while (!token.empty());
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(seen.size(), 5u);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(core_->list_runs({.filter = {.case_name = "F11"}}).runs.size(), 5u);
  EXPECT_EQ(core_->list_runs({.filter = {.case_name = "F14"}}).runs.size(), 0u);
}

TEST_F(ServiceTest, NewestFirstPagesDownFromTheNewestWithFiltersAndBefore) {
  // 7 runs in 7 batches; runs 2, 4 and 6 (by submission) are of case F14.
  std::vector<std::int64_t> ids;
  std::vector<std::int64_t> batches;
  for (int i = 0; i < 7; ++i) {
    const std::string spec =
        i % 2 == 1 ? R"({"name":"F14","wave":{"type":"focused","focus_amplitude":)" +
                         std::to_string(0.01 * (i + 1)) + R"(,"tp":1.0},"duration":2.0,"dt":0.01})"
                   : f11(0.01 * (i + 1));
    const auto submitted = core_->submit_run({.spec_json = spec});
    ids.push_back(submitted.runs[0].id);
    batches.push_back(submitted.batch.id);
  }
  const std::vector<std::int64_t> newest(ids.rbegin(), ids.rend());
  std::vector<std::int64_t> seen;
  std::string token;
  int pages = 0;
  do {
    const auto page =
        core_->list_runs({.page_size = 3, .page_token = token, .order = ListOrder::kNewestFirst});
    for (const auto& run : page.runs) seen.push_back(run.id);
    token = page.next_page_token;
    ++pages;
  } while (!token.empty() && pages < 10);
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(seen, newest);
  // The default stays the id order of clients that send no order.
  std::vector<std::int64_t> oldest;
  for (const auto& run : core_->list_runs({}).runs) oldest.push_back(run.id);
  EXPECT_EQ(oldest, ids);
  // Filters hold in both orders; before_id keeps ids below it.
  std::vector<std::int64_t> f14;
  for (const auto& run :
       core_->list_runs({.filter = {.case_name = "F14"}, .order = ListOrder::kNewestFirst}).runs) {
    f14.push_back(run.id);
  }
  EXPECT_EQ(f14, (std::vector<std::int64_t>{ids[5], ids[3], ids[1]}));
  std::vector<std::int64_t> below;
  for (const auto& run :
       core_
           ->list_runs(
               {.filter = {.before_id = ids[4]}, .page_size = 2, .order = ListOrder::kNewestFirst})
           .runs) {
    below.push_back(run.id);
  }
  EXPECT_EQ(below, (std::vector<std::int64_t>{ids[3], ids[2]}));
  // A token of one order is refused in the other, naming the order it belongs to.
  const auto first = core_->list_runs({.page_size = 2, .order = ListOrder::kNewestFirst});
  ASSERT_FALSE(first.next_page_token.empty());
  EXPECT_SERVICE_ERROR(core_->list_runs({.page_size = 2, .page_token = first.next_page_token}),
                       ErrorCode::kInvalidArgument, "newest_first");
  EXPECT_SERVICE_ERROR(core_->list_runs({.filter = {.before_id = -3}}), ErrorCode::kInvalidArgument,
                       "before_id = -3");
  // Batches the same way.
  std::vector<std::int64_t> seen_batches;
  token.clear();
  pages = 0;
  do {
    const auto page = core_->list_batches(
        {.page_size = 4, .page_token = token, .order = ListOrder::kNewestFirst});
    for (const auto& batch : page.batches) seen_batches.push_back(batch.id);
    token = page.next_page_token;
    ++pages;
  } while (!token.empty() && pages < 10);
  EXPECT_EQ(seen_batches, std::vector<std::int64_t>(batches.rbegin(), batches.rend()));
  std::vector<std::int64_t> batches_below;
  for (const auto& batch :
       core_->list_batches({.filter = {.before_id = batches[2]}, .order = ListOrder::kNewestFirst})
           .batches) {
    batches_below.push_back(batch.id);
  }
  EXPECT_EQ(batches_below, (std::vector<std::int64_t>{batches[1], batches[0]}));
}

TEST_F(ServiceTest, DeleteTakesWholeBatchesAndRefusesWhatMustStay) {
  const auto pair = core_->submit_pair({.base_specs_json = {f11(0.05)}});
  ASSERT_EQ(wait_for_batch(*core_, pair.batch.id).state, RunState::kSucceeded);
  // The same spec again: its crest twin is answered from the first pair's stored result.
  const auto single = core_->submit_run({.spec_json = f11(0.05)});
  ASSERT_EQ(single.reused_runs, 1);
  const auto blocked = core_->submit_run({.spec_json = f11(0.07, R"(,"block":true)")});
  ASSERT_TRUE(
      wait_until([&] { return core_->get_run(blocked.runs[0].id).state == RunState::kRunning; }));

  EXPECT_SERVICE_ERROR(core_->delete_runs({}), ErrorCode::kInvalidArgument, "run_ids, batch_ids");
  EXPECT_SERVICE_ERROR(core_->delete_runs({.run_ids = {4242}}), ErrorCode::kNotFound, "4242");
  EXPECT_SERVICE_ERROR(core_->delete_runs({.batch_ids = {-1}}), ErrorCode::kInvalidArgument,
                       "batch_ids = -1");
  // A pair is never split.
  EXPECT_SERVICE_ERROR(core_->delete_runs({.run_ids = {pair.runs[0].id}}),
                       ErrorCode::kFailedPrecondition,
                       "run " + std::to_string(pair.runs[0].id) +
                           " is one of the 2 runs of batch " + std::to_string(pair.batch.id));
  // Its result is reused by the single run's batch, which is kept.
  EXPECT_SERVICE_ERROR(core_->delete_runs({.batch_ids = {pair.batch.id}}),
                       ErrorCode::kFailedPrecondition, "(kept) reuses the result of its run");
  // A running run: cancel it first.
  EXPECT_SERVICE_ERROR(core_->delete_runs({.run_ids = {blocked.runs[0].id}}),
                       ErrorCode::kFailedPrecondition, "is RUNNING (cancel it first)");
  // All or nothing: the pair and the single run named with the running one delete nothing.
  EXPECT_SERVICE_ERROR(core_->delete_runs({.run_ids = {blocked.runs[0].id},
                                           .batch_ids = {pair.batch.id, single.batch.id}}),
                       ErrorCode::kFailedPrecondition, "nothing was deleted");
  EXPECT_NO_THROW(core_->get_batch(pair.batch.id));

  // The watchers of everything hear of each deletion (none of a refusal or a dry run).
  std::mutex mutex;
  std::vector<DeletedRecords> deletions;
  Subscription all = core_->watch_all([](const RunRecord&) {}, [](const BatchRecord&) {},
                                      [&](const DeletedRecords& deleted) {
                                        std::lock_guard lock(mutex);
                                        deletions.push_back(deleted);
                                      });
  // A dry run names what would go; then the pair and its reuser go together.
  const auto dry = core_->delete_runs({.run_ids = {pair.runs[0].id, pair.runs[1].id},
                                       .batch_ids = {single.batch.id},
                                       .dry_run = true});
  EXPECT_EQ(dry.batch_ids, (std::vector<std::int64_t>{pair.batch.id, single.batch.id}));
  EXPECT_EQ(dry.decompositions, 1);
  // Two runs and two parts of 201 float64 samples each; the reused run stores nothing.
  EXPECT_EQ(dry.sample_bytes, 4 * 201 * 8);
  EXPECT_NO_THROW(core_->get_batch(pair.batch.id));
  const auto done = core_->delete_runs(
      {.run_ids = {pair.runs[0].id, pair.runs[1].id}, .batch_ids = {single.batch.id}});
  EXPECT_EQ(done.run_ids,
            (std::vector<std::int64_t>{pair.runs[0].id, pair.runs[1].id, single.runs[0].id}));
  EXPECT_SERVICE_ERROR(core_->get_batch(pair.batch.id), ErrorCode::kNotFound, "no batch");
  EXPECT_SERVICE_ERROR(core_->get_run(single.runs[0].id), ErrorCode::kNotFound, "no run");
  {
    std::lock_guard lock(mutex);
    ASSERT_EQ(deletions.size(), 1u);
    EXPECT_EQ(deletions[0].batch_ids, done.batch_ids);
    EXPECT_EQ(deletions[0].run_ids, done.run_ids);
  }
  all.reset();
  // A new submission of the deleted spec runs afresh (nothing left to reuse).
  const auto again = core_->submit_run({.spec_json = f11(0.05)});
  EXPECT_EQ(again.reused_runs, 0);
  core_->cancel_run(blocked.runs[0].id);
}

TEST_F(ServiceTest, PruneDeletesFinishedBatchesByStateAndAgeAndKeepsProtectedOnes) {
  const auto ok = core_->submit_run({.spec_json = f11(0.01)});
  const auto failed = core_->submit_run({.spec_json = f11(0.02, R"(,"fail":"boom")")});
  ASSERT_EQ(wait_for_batch(*core_, ok.batch.id).state, RunState::kSucceeded);
  ASSERT_EQ(wait_for_batch(*core_, failed.batch.id).state, RunState::kFailed);
  const auto reuser = core_->submit_run({.spec_json = f11(0.01)});  // reuses ok's run

  EXPECT_SERVICE_ERROR(core_->prune({}), ErrorCode::kInvalidArgument, "at least one criterion");
  EXPECT_SERVICE_ERROR(core_->prune({.states = {RunState::kRunning}}), ErrorCode::kInvalidArgument,
                       "states[0] = RUNNING");
  EXPECT_SERVICE_ERROR(core_->prune({.older_than_s = -1.0}), ErrorCode::kInvalidArgument,
                       "older_than_s = -1");
  // Nothing is an hour old.
  EXPECT_TRUE(core_->prune({.older_than_s = 3600.0}).batch_ids.empty());
  const auto failed_only = core_->prune({.states = {RunState::kFailed}, .dry_run = true});
  EXPECT_EQ(failed_only.batch_ids, std::vector<std::int64_t>{failed.batch.id});
  // The reused batch alone is kept (its reuser is not selected); every finished batch older
  // than 0 s includes the reuser, so all three go.
  const auto kept_case = core_->prune({.batch_ids = {ok.batch.id}});
  ASSERT_EQ(kept_case.kept.size(), 1u);
  EXPECT_EQ(kept_case.kept[0].batch_id, ok.batch.id);
  EXPECT_TRUE(kept_case.batch_ids.empty());
  std::this_thread::sleep_for(5ms);  // created_at < now - 0 s
  const auto all = core_->prune({.older_than_s = 0.0});
  EXPECT_EQ(all.batch_ids,
            (std::vector<std::int64_t>{ok.batch.id, failed.batch.id, reuser.batch.id}));
  EXPECT_TRUE(core_->list_runs({}).runs.empty());
}

TEST_F(ServiceTest, StartRecoversInterruptedRunsAndMissingDecompositions) {
  core_.reset();
  std::int64_t interrupted = 0;
  std::int64_t completed_pair = 0;
  {
    // Leave the database as a killed server would: one run RUNNING, and one pair whose
    // members both SUCCEEDED with its decomposition claimed but never stored.
    Store store(temp_path() / "data");
    NewRun run;
    run.spec_json = canonical_json(json::parse(f11()));
    run.spec_hash = sha256_hex(run.spec_json);
    run.engine_version = engine_.version();
    interrupted = store.create_batch({.phases_deg = {0}}, {run})->run_ids[0];
    store.mark_running(interrupted);
    NewRun twin = run;
    twin.phase_deg = 180;
    const auto pair =
        store.create_batch({.kind = BatchKind::kPair, .phases_deg = {0, 180}}, {run, twin});
    completed_pair = pair->id;
    SineEngine direct;
    RunContext context{[](double) {}, [] { return false; }};
    for (const auto id : pair->run_ids) {
      store.mark_running(id);
      json spec = json::parse(f11());
      spec["wave"]["phase_deg"] = store.get_run(id)->phase_deg;
      store.complete_run(id, direct.run(spec.dump(), context).channels, "");
    }
    store.claim_decomposition(completed_pair, 0, pair->run_ids, {0, 180});
  }
  auto core = make_core();
  core->start();
  EXPECT_EQ(wait_for_batch(*core, core->get_run(interrupted).batch_id).state, RunState::kSucceeded);
  EXPECT_EQ(wait_for_batch(*core, completed_pair).state, RunState::kSucceeded);
  EXPECT_EQ(core->get_decomposition(completed_pair, 0).state, DecompositionState::kSucceeded);
}

TEST_F(ServiceTest, ConcurrentSubmitCancelAndWatchLeaveAConsistentStore) {
  // Four clients submit pairs at once while a fifth cancels every third batch and watchers
  // come and go; afterwards every batch is final, every succeeded pair has exactly one
  // decomposition, and the database is sound.
  constexpr int kClients = 4;
  constexpr int kPairsPerClient = 8;
  std::mutex mutex;
  std::vector<std::int64_t> batches;
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      for (int p = 0; p < kPairsPerClient; ++p) {
        const double amplitude = 0.01 + 0.001 * (c * kPairsPerClient + p);
        const auto submitted = core_->submit_pair({.base_specs_json = {f11(amplitude)}});
        auto watch = core_->watch_batch(submitted.batch.id, [](const BatchRecord&) {});
        std::lock_guard lock(mutex);
        batches.push_back(submitted.batch.id);
      }
    });
  }
  std::thread canceller([&] {
    for (int round = 0; round < 50; ++round) {
      std::vector<std::int64_t> snapshot;
      {
        std::lock_guard lock(mutex);
        snapshot = batches;
      }
      for (std::size_t i = 0; i < snapshot.size(); i += 3) {
        try {
          core_->cancel_batch(snapshot[i]);
        } catch (const ServiceError& e) {
          EXPECT_EQ(e.code(), ErrorCode::kFailedPrecondition) << e.what();
        }
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  for (auto& client : clients) client.join();
  canceller.join();
  ASSERT_EQ(batches.size(), static_cast<std::size_t>(kClients * kPairsPerClient));
  int succeeded = 0;
  for (const auto id : batches) {
    const auto batch = wait_for_batch(*core_, id);
    if (batch.state == RunState::kSucceeded) {
      ++succeeded;
      EXPECT_EQ(core_->get_decomposition(id, 0).state, DecompositionState::kSucceeded);
    } else {
      EXPECT_EQ(batch.state, RunState::kCancelled) << "batch " << id;
    }
  }
  EXPECT_EQ(analyzer_.calls.load(), succeeded) << "a pair decomposed twice or not at all";
  core_.reset();
  Store store(temp_path() / "data");
  EXPECT_EQ(store.integrity_check(), "ok");
  EXPECT_EQ(store.count_queued(), 0);
}

TEST(ServiceOptionsTest, DefaultsAreValid) {
  EXPECT_NO_THROW(validate(ServiceOptions{}));
  EXPECT_THROW(validate(ServiceOptions{.max_queued_runs = 0}), std::invalid_argument);
}

TEST_F(ServiceTest, WatchAllSeesRunsAndBatchesCreatedAfterItInOrder) {
  std::mutex mutex;
  std::vector<RunRecord> runs;
  std::vector<BatchRecord> batches;
  Subscription all = core_->watch_all(
      [&](const RunRecord& run) {
        std::lock_guard lock(mutex);
        runs.push_back(run);
      },
      [&](const BatchRecord& batch) {
        std::lock_guard lock(mutex);
        batches.push_back(batch);
      });
  {
    std::lock_guard lock(mutex);
    EXPECT_TRUE(runs.empty()) << "no snapshot";
  }
  const auto submitted = core_->submit_pair({.base_specs_json = {f11()}});
  EXPECT_EQ(wait_for_batch(*core_, submitted.batch.id).state, RunState::kSucceeded);
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard lock(mutex);
    return !batches.empty() && batches.back().state == RunState::kSucceeded;
  }));
  all.reset();
  std::lock_guard lock(mutex);
  for (const auto id : submitted.batch.run_ids) {
    std::vector<RunState> states;
    for (const auto& run : runs) {
      if (run.id == id) states.push_back(run.state);
    }
    ASSERT_FALSE(states.empty()) << "run " << id;
    EXPECT_EQ(states.front(), RunState::kQueued) << "the creation comes first";
    EXPECT_EQ(states.back(), RunState::kSucceeded);
    // States only move forward (QUEUED, RUNNING..., SUCCEEDED).
    EXPECT_TRUE(std::is_sorted(states.begin(), states.end(), [](RunState a, RunState b) {
      const auto rank = [](RunState s) {
        return s == RunState::kQueued ? 0 : s == RunState::kRunning ? 1 : 2;
      };
      return rank(a) < rank(b);
    }));
  }
  EXPECT_EQ(batches.front().state, RunState::kQueued);
}

TEST_F(ServiceTest, ErrorsNameTheirFieldAndAFailedDecompositionIsARecord) {
  const ServiceError spec = error_of([&] { core_->submit_run({.spec_json = f11(-1.0)}); });
  EXPECT_EQ(spec.field(), "wave.focus_amplitude") << spec.what();
  const ServiceError page = error_of([&] { core_->list_runs({.page_size = -1}); });
  EXPECT_EQ(page.field(), "page_size") << page.what();
  EXPECT_EQ(error_of([&] { core_->get_run(4242); }).field(), "");

  // HalfSumAnalyzer refuses four-phase sets.
  const auto set = core_->submit_pair({.base_specs_json = {f11()}, .phases_deg = kFourPhases});
  EXPECT_EQ(wait_for_batch(*core_, set.batch.id).state, RunState::kFailed);
  const DecompositionRecord failed = core_->decomposition_record(set.batch.id, 0);
  EXPECT_EQ(failed.state, DecompositionState::kFailed);
  EXPECT_NE(failed.error.find("[0, 180] pairs only"), std::string::npos) << failed.error;
  EXPECT_SERVICE_ERROR(core_->decomposition_parts(set.batch.id, 0), ErrorCode::kFailedPrecondition,
                       "failed: ");
}

TEST_F(ServiceTest, SpectraNeedExactlyOneIdAndASeriesAnalyzer) {
  const auto submitted = core_->submit_run({.spec_json = f11()});
  wait_for_batch(*core_, submitted.batch.id);
  EXPECT_SERVICE_ERROR(core_->spectra({}), ErrorCode::kInvalidArgument, "exactly one");
  EXPECT_SERVICE_ERROR(core_->spectra({.batch_id = 1, .run_id = 1}), ErrorCode::kInvalidArgument,
                       "exactly one");
  EXPECT_SERVICE_ERROR(core_->spectra({.run_id = submitted.runs[0].id, .max_frequency_hz = -2}),
                       ErrorCode::kInvalidArgument, "max_frequency_hz = -2");
  EXPECT_SERVICE_ERROR(core_->spectra({.run_id = submitted.runs[0].id, .channels = {"surge"}}),
                       ErrorCode::kNotFound, "channel = 'surge'");
  // This core was made without one.
  EXPECT_SERVICE_ERROR(core_->spectra({.run_id = submitted.runs[0].id}), ErrorCode::kInternal,
                       "no series analyzer");
}

}  // namespace
}  // namespace basintwin::server
