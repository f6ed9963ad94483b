// The calibrations table (schema version 4): one row per calibration submitted to the server
// (docs/calibration.md, "The server job"), in the store's database file and under its
// durability rules (every write one BEGIN IMMEDIATE transaction on the store's writer,
// synchronous=FULL; reads on its read pool).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "server/storage/records.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

struct CalibrationRecord {
  std::int64_t id = 0;
  std::string name;   // the spec's name
  std::string label;  // the submitter's label ("" when none)
  // The spec as the server checked it (JSON; records inline or named by stored run id);
  // read by get with details only ("" otherwise: inline records can be megabytes).
  std::string spec_json;
  std::string base_floater;        // id of the base floater
  std::string calibrated_floater;  // id the fitted floater gets
  RunState state = RunState::kQueued;
  std::string error;  // why it FAILED (or the stop reason of a CANCELLED one)
  int attempts = 0;   // times the fit was started
  // The latest progress (JSON object: iteration, cost, trust_region_radius, engine runs...).
  std::string progress_json = "{}";
  // Set once the fit ended with a result (SUCCEEDED, or FAILED with Ceres' FAILURE); only
  // read by get_calibration with details.
  std::optional<std::string> result_json, history_json, floater_json, curves_json;
  TimestampMs created_at = 0;
  std::optional<TimestampMs> started_at, finished_at;
};

struct NewCalibration {
  std::string name, label, spec_json, base_floater, calibrated_floater;
};

// What finish_calibration stores with the final state.
struct CalibrationOutcomeRecord {
  RunState state = RunState::kSucceeded;
  std::string error;
  std::string progress_json = "{}";
  std::optional<std::string> result_json, history_json, floater_json, curves_json;
};

class CalibrationStore {
 public:
  explicit CalibrationStore(Store& store) : store_(store) {}

  // Inserts a QUEUED calibration; returns its id.
  std::int64_t insert(const NewCalibration& calibration);
  // The record; with details the spec, result, history, floater and curves too.
  std::optional<CalibrationRecord> get(std::int64_t id, bool details = false);
  // Calibrations with id > after_id (in id order), of the state when given, at most limit.
  std::vector<CalibrationRecord> list(std::optional<RunState> state, std::int64_t after_id,
                                      int limit);
  // QUEUED calibrations in submission order.
  std::vector<std::int64_t> queued_ids();
  // An active (QUEUED or RUNNING) or SUCCEEDED calibration whose fitted floater gets this id.
  std::optional<std::int64_t> find_by_floater(const std::string& calibrated_floater);
  // QUEUED -> RUNNING (attempts + 1, started_at now). False when it was not QUEUED.
  bool mark_running(std::int64_t id);
  // RUNNING: the latest progress. False when it is not RUNNING.
  bool update_progress(std::int64_t id, const std::string& progress_json);
  // RUNNING -> the outcome's terminal state with what it carries. False when not RUNNING.
  bool finish(std::int64_t id, const CalibrationOutcomeRecord& outcome);
  // QUEUED -> CANCELLED. False when it was not QUEUED.
  bool cancel_queued(std::int64_t id);
  // RUNNING -> QUEUED (a drain stopped the fit; it starts again from the beginning, and the
  // stopped start does not count as an attempt).
  bool requeue(std::int64_t id);
  // Start-up after a crash: every RUNNING calibration goes back to QUEUED, or to FAILED
  // ("interrupted ...") once it has been started max_attempts times. Returns the requeued
  // ids in id order.
  std::vector<std::int64_t> requeue_interrupted(int max_attempts);

 private:
  Store& store_;
};

}  // namespace basintwin::server
