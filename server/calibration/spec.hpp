// The calibration spec (docs/calibration.md): a base floater, the free parameters (paths into
// its JSON definition with bounds, a scale and an initial value), the targets the fit matches
// (records as time series, features of the decay analysis), and the solver's settings.
// Reading it checks everything a fit needs before the first engine run: every problem is a
// FieldError naming the spec field ("parameters[1].lower"), the value and what is allowed.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/decay.hpp"
#include "engine/cases/case_parser.hpp"
#include "engine/cases/case_spec.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/floaters/floater_spec.hpp"
#include "engine/io/csv.hpp"
#include "server/calibration/param_path.hpp"

namespace basintwin::calibration {

struct Parameter {
  ParameterPath path;
  double initial = 0.0;  // in the document's units (prototype units when it has "scale")
  double lower = 0.0;
  double upper = 0.0;
  double scale = 1.0;  // typical size: the solver works on value / scale; > 0
  double step = 0.0;   // central-difference step [document units]; default 1e-3 * scale
};

enum class TargetType { kRecord, kNaturalPeriod, kDampingRatio };
std::string to_string(TargetType type);

// A target compares a simulation of `case_index` (a case run with the candidate floater)
// with a measurement: residuals r = sqrt(weight) * (simulated - measured) / uncertainty.
struct Target {
  std::string name;
  TargetType type = TargetType::kRecord;
  std::size_t case_index = 0;  // into CalibrationSpec::cases (equal cases run once)
  double weight = 1.0;
  // Records: the channels compared, the window [s] and one uncertainty per channel [unit of
  // the channel]. The measured channels on the simulation's sample times in the window.
  std::vector<std::string> channels;
  double window_start = 0.0, window_end = 0.0;
  std::vector<double> uncertainties;
  std::vector<std::vector<double>> measured;  // [channel][sample in the window]
  // Features: the channel analysed, the decay analysis options, the amplitude a damping
  // ratio is read at (none: the mean ratio over the half cycles), the measured value and its
  // uncertainty.
  std::string channel;
  analysis::DecayOptions decay;
  std::optional<double> amplitude;
  double measured_value = 0.0;
  double uncertainty = 1.0;
};

struct SolverSettings {
  int max_iterations = 50;             // Levenberg-Marquardt iterations at most
  double function_tolerance = 1e-10;   // stop when |d cost| / cost < this
  double gradient_tolerance = 1e-12;   // stop when the projected gradient's max norm < this
  double parameter_tolerance = 1e-10;  // stop when |d u| / (|u| + tol) < this (u = x / scale)
  double relative_step = 1e-3;         // default central-difference step: relative_step * scale
  int threads = 0;                     // engine runs in parallel; 0 = the machine's cores
  double max_wall_seconds = 3600.0;    // a fit stops (NO_CONVERGENCE) after this
  // Covariance: eigenvalues of J^T J (scaled parameters) below this fraction of the largest
  // are a rank deficiency: the parameters of those directions are not identifiable.
  double rank_tolerance = 1e-8;
};

struct CalibrationSpec {
  std::string name;
  nlohmann::json base_document;  // the base floater's JSON definition, as written
  floaters::FloaterSpec base;    // ... as read by the floater reader
  std::string calibrated_id;     // id of the calibrated floater (default "<base id>-cal")
  std::vector<Parameter> parameters;
  std::vector<cases::CaseSpec> cases;  // each a case run with the candidate floater
  std::vector<Target> targets;
  SolverSettings solver;
};

// Reads the spec. Files it names (CSV records, and files the cases name) are read relative
// to base_dir; without one, a file is an error. Records given as `{"simulate": FLOATER}` are
// simulated here (one engine run each, with optional seeded Gaussian noise), so a synthetic
// study is one file.
cases::ParseResult<CalibrationSpec> parse_calibration_spec(
    const nlohmann::json& doc, const std::optional<std::filesystem::path>& base_dir = {});

// Samples a run of the case has (at 0, dt, ..., dt = 1 / output rate).
std::size_t simulated_samples(const cases::CaseSpec& c);

// The floater definition with the given values written at the parameters' paths, and the
// floater reader's result for it (errors named by the reader, e.g. "floater.heave_plates[0]
// .axial_cd = -1 is not allowed: must be >= 0").
struct Candidate {
  nlohmann::json document;
  floaters::FloaterParseResult floater;
};
Candidate make_candidate(const CalibrationSpec& spec, const std::vector<double>& values);

}  // namespace basintwin::calibration
