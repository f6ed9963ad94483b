// The calibration fit (docs/calibration.md): bounded nonlinear least squares over the spec's
// parameters with Ceres Solver's Levenberg-Marquardt. Every residual evaluation runs the
// spec's cases with a candidate floater (sim::run_case); the Jacobian is a central difference
// per parameter (step from the parameter's scale), its 2n perturbed runs in parallel on a
// small thread pool. A run that fails (divergence, a floater the reader refuses) rejects the
// step. The result is a value; write_calibration_outputs puts it in a folder.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "server/calibration/spec.hpp"

namespace basintwin::calibration {

struct ParameterResult {
  std::string path;
  std::vector<std::string> tied;  // paths written with the same value
  double initial = 0.0, final = 0.0, lower = 0.0, upper = 0.0, scale = 1.0;
  // Standard deviation [document units] from the covariance; nullopt when the targets do not
  // identify the parameter (or the covariance could not be formed).
  std::optional<double> std_dev;
  bool identifiable = true;
  bool at_bound = false;  // within 1e-9 of the scale of a bound (its std_dev is then optimistic)
};

struct TargetResult {
  std::string name;
  TargetType type = TargetType::kRecord;
  std::size_t residuals = 0;
  double cost_before = 0.0, cost_after = 0.0;  // 1/2 sum r^2 of its residuals
  double rms_before = 0.0, rms_after = 0.0;    // sqrt(mean (sim - measured)^2) [channel unit]
  // Features: the measured value and the simulated one before and after.
  std::optional<double> measured, before, after;
};

struct IterationRecord {
  int iteration = 0;
  double cost = 0.0;
  double gradient_max_norm = 0.0;
  double step_norm = 0.0;
  bool step_accepted = true;
  double wall_seconds = 0.0;
  double trust_region_radius = 0.0;  // Ceres' radius after the iteration [scaled units]
  std::size_t engine_runs = 0;       // engine runs done so far (the initial point's included)
  std::vector<double> values;        // the parameters after the iteration [document units]
};

// The fitted and measured series of a record or pair target, for plots: on the simulation's
// sample times t0, t0 + dt, ... inside the target's window, the measured series, the
// simulation at the initial parameters and at the fitted ones [the channel's unit].
struct TargetCurve {
  std::string target;  // the target's name
  std::string series;  // "surge" (a record) or "surge.even_sub" (a pair's part)
  double t0 = 0.0, dt = 0.0;
  std::vector<double> measured, before, after;
};

struct CalibrationResult {
  std::string name, base_id, calibrated_id;
  double initial_cost = 0.0, final_cost = 0.0;  // 1/2 sum r^2
  int iterations = 0;                           // Levenberg-Marquardt iterations
  std::string termination;  // CONVERGENCE, NO_CONVERGENCE or FAILURE (Ceres' names)
  std::string message;      // Ceres' stop reason, e.g. "Function tolerance reached. ..."
  bool converged = false;
  std::vector<ParameterResult> parameters;
  std::vector<std::string> not_identifiable;  // paths
  std::vector<std::string> warnings;
  std::string covariance_method;
  double residual_variance = 0.0;  // s^2 = 2 F / (m - n)
  int rank = 0;                    // of the scaled J^T J
  std::vector<TargetResult> targets;
  std::vector<IterationRecord> history;
  std::size_t residual_count = 0;
  std::size_t engine_runs = 0;
  std::size_t failed_evaluations = 0;  // rejected steps: a run failed
  std::string last_failure;            // the message of the last one
  int threads = 1;
  double wall_seconds = 0.0;
  nlohmann::json calibrated_document;  // the floater definition with the fitted values
  std::vector<TargetCurve> curves;     // record and pair targets (empty before the final run)
};

// Thrown by calibrate() when CalibrateControl::cancelled asked it to stop.
struct CalibrationCancelled : std::runtime_error {
  CalibrationCancelled() : std::runtime_error("calibration cancelled") {}
};

struct CalibrateControl {
  // After each iteration (progress lines, a server job's events).
  std::function<void(const IterationRecord&)> on_iteration;
  // After each engine run, with the runs done so far (called from the run threads).
  std::function<void(std::size_t runs_done)> on_run;
  // Polled by the engine runs in flight (sim::RunControl) and after every iteration (a Ceres
  // IterationCallback returning SOLVER_ABORT): true stops the fit with CalibrationCancelled
  // within about one engine step of every run in flight.
  std::function<bool()> cancelled;
};

// Runs the fit. Throws std::runtime_error when the initial parameters' runs fail (nothing to
// start from), naming the target's case and the engine's message; CalibrationCancelled when
// control.cancelled turned true.
CalibrationResult calibrate(const CalibrationSpec& spec, const CalibrateControl& control = {});

nlohmann::json to_json(const CalibrationResult& result);
// The cost history: one object per iteration (iteration, cost, gradient_max_norm, step_norm,
// step_accepted, wall_s, trust_region_radius, engine_runs, values {path: value}).
nlohmann::json history_json(const CalibrationResult& result);
// The curves, each series decimated to at most max_points samples (every k-th sample, k the
// smallest that fits; dt multiplied by k; 0: all samples).
nlohmann::json curves_json(const CalibrationResult& result, std::size_t max_points = 0);

// DIR/result.json (to_json), DIR/history.csv (one row per iteration: iteration, cost,
// gradient_max_norm, step_norm, step_accepted, wall_s, then each parameter), and
// DIR/<calibrated_id>.json (the calibrated floater definition, usable inline in a case).
// Creates DIR; throws std::runtime_error naming the file when one cannot be written.
void write_calibration_outputs(const CalibrationResult& result, const std::filesystem::path& dir);

}  // namespace basintwin::calibration
