// The calibration spec (docs/calibration.md): a base floater, the free parameters (paths into
// its JSON definition with bounds, a scale and an initial value), the targets the fit matches
// (records as time series, features of the decay analysis), and the solver's settings.
// Reading it checks everything a fit needs before the first engine run: every problem is a
// FieldError naming the spec field ("parameters[1].lower"), the value and what is allowed.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/analysis/decay.hpp"
#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/cases/case_parser.hpp"
#include "engine/cases/case_spec.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/floaters/floater_spec.hpp"
#include "engine/io/csv.hpp"
#include "engine/sim/run.hpp"
#include "server/calibration/param_path.hpp"

namespace basintwin::calibration {

struct Parameter {
  ParameterPath path;
  // Further paths written with the same value (one parameter for a symmetric pair of lines,
  // or for several identical plates): "tied" in the spec.
  std::vector<ParameterPath> tied;
  double initial = 0.0;  // in the document's units (prototype units when it has "scale")
  double lower = 0.0;
  double upper = 0.0;
  double scale = 1.0;  // typical size: the solver works on value / scale; > 0
  double step = 0.0;   // central-difference step [document units]; default 1e-3 * scale
};

enum class TargetType { kRecord, kNaturalPeriod, kDampingRatio, kPair, kPeakRatio, kChannelRatio };
std::string to_string(TargetType type);
// Record-like targets (time series compared sample by sample): record and pair.
bool is_series(TargetType type);
// Features of a crest/trough pair's decomposition summary: peak_ratio and channel_ratio.
bool is_pair_feature(TargetType type);

// A pair target's compared series: a part of the decomposition, or one of the raw records.
enum class PairPart { kOdd, kEven, kEvenSub, kEvenSuper, kCrest, kTrough };
std::string to_string(PairPart part);
std::optional<PairPart> pair_part_from(const std::string& name);
// One compared series of a record or pair target: a channel (and for a pair, its part).
struct Series {
  std::string channel;
  PairPart part = PairPart::kCrest;  // records: the record itself
  std::string label() const;         // "surge" or "surge.even_sub"
};

// A target compares a simulation of `case_index` (a case run with the candidate floater)
// with a measurement: residuals r = sqrt(weight) * (simulated - measured) / uncertainty.
struct Target {
  std::string name;
  TargetType type = TargetType::kRecord;
  std::size_t case_index = 0;  // into CalibrationSpec::cases (equal cases run once)
  // Pairs and pair features: the trough twin of case_index (its wave phase + 180 deg).
  std::size_t trough_case_index = 0;
  double weight = 1.0;
  // Records and pairs: the series compared (a record's channels; a pair's channels x parts),
  // the window [s] and one uncertainty per series [unit of the channel]. The measured series
  // on the simulation's sample times in the window.
  std::vector<Series> series;
  double window_start = 0.0, window_end = 0.0;
  std::vector<double> uncertainties;
  std::vector<std::vector<double>> measured;  // [series][sample in the window]
  // Pair features: value = peak(channel, part) / peak(reference_channel, reference_part),
  // the peaks of the decomposition summary (analysis::summarize) of the crest/trough pair.
  PairPart part = PairPart::kOdd;
  std::string reference_channel;
  PairPart reference_part = PairPart::kOdd;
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

// Where a spec read by a server finds what a file system would give the offline command:
// measured records stored as runs, and floaters it knows by id beyond the built-ins.
struct SpecSources {
  // {"run": ID}: the stored run's channels as a table. Throws std::invalid_argument saying
  // what is wrong (no such run, not SUCCEEDED). Empty: {"run": ...} is refused.
  std::function<io::TimeSeriesTable(std::int64_t run_id)> stored_run;
  // A measured pair {"batch": ID}: the ids of the crest (phase 0) and trough (phase 180)
  // runs of the stored pair batch's first group. Throws std::invalid_argument as stored_run.
  std::function<std::pair<std::int64_t, std::int64_t>(std::int64_t batch_id)> stored_pair;
  // A floater by id that is not a built-in (its JSON definition), nullopt when unknown.
  std::function<std::optional<nlohmann::json>(const std::string& id)> floater;
  // The ids `floater` knows, for messages ("" when none).
  std::function<std::string()> floater_ids;
  // False: `{"simulate": FLOATER}` measurements are not run (a check at submission, the
  // runs are the job's); their targets are checked against the channels the case's runs
  // record and the result holds no usable spec (its value is for errors only).
  bool simulate_measurements = true;
};

// Reads the spec. Files it names (CSV records, and files the cases name) are read relative
// to base_dir; without one, a file is an error. Records given as `{"simulate": FLOATER}` are
// simulated here (one engine run each, with optional seeded Gaussian noise), so a synthetic
// study is one file. A record may also be `{"csv_text": "time,surge\n..."}` (the CSV's
// contents inline) or, with sources.stored_run, `{"run": ID}`; a measured pair `{"pair":
// [CREST_ID, TROUGH_ID]}` or `{"batch": ID}` (sources.stored_pair).
cases::ParseResult<CalibrationSpec> parse_calibration_spec(
    const nlohmann::json& doc, const std::optional<std::filesystem::path>& base_dir = {},
    const SpecSources& sources = {});

// Samples a run of the case has (at 0, dt, ..., dt = 1 / output rate).
std::size_t simulated_samples(const cases::CaseSpec& c);

// The trough-focused twin of a case: the same case with its wave's phase shifted by 180 deg
// (as the server's pairs and the catalogue's "i" cases), named "<name>-trough".
cases::CaseSpec trough_twin(const cases::CaseSpec& crest);

// The crest/trough pair of records decomposed as the server's HarmonicAnalyzer and the
// offline `decompose` do (every channel both records have, the default sub/super cut-off from
// the first wave gauge's odd part), and the summary of its parts' peaks. Throws
// std::invalid_argument with the analysis's message.
struct PairAnalysis {
  io::TimeSeriesTable crest, trough;
  analysis::Decomposition decomposition;  // its time axis is the records' common one
  std::vector<analysis::ChannelSummary> summary;
  // The series of a channel's part (the raw records for kCrest, kTrough); nullptr if absent.
  const std::vector<double>* series(const std::string& channel, PairPart part) const;
  // The peak of a part as the summary defines it (analysis::PartPeak::peak: the largest
  // |x - baseline| for even and even_sub, |x| for odd and even_super); NaN if absent.
  double peak(const std::string& channel, PairPart part) const;
};
PairAnalysis analyse_pair(io::TimeSeriesTable crest, io::TimeSeriesTable trough);

// A run's channels as a table (time 0, dt, ...).
io::TimeSeriesTable table_of(const sim::RunOutput& out);

// The floater definition with the given values written at the parameters' paths, and the
// floater reader's result for it (errors named by the reader, e.g. "floater.heave_plates[0]
// .axial_cd = -1 is not allowed: must be >= 0").
struct Candidate {
  nlohmann::json document;
  floaters::FloaterParseResult floater;
};
Candidate make_candidate(const CalibrationSpec& spec, const std::vector<double>& values);

}  // namespace basintwin::calibration
