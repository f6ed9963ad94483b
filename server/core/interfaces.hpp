// What the service core asks of the engine and the analysis library, as injected
// interfaces: the server runs whatever RunEngine and PairAnalyzer it is given (the real
// engine in the shipped binary, small deterministic doubles in tests).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "server/storage/channel.hpp"
#include "server/storage/records.hpp"

namespace basintwin::server {

// What one run produced: its channels (docs/conventions.md names) and the version of the
// engine that made them (empty: the version given at submission stands).
struct RunOutput {
  std::vector<Channel> channels;
  std::string engine_version;
};

// Given to RunEngine::run by the executor.
struct RunContext {
  // Fraction of simulated time done, in [0, 1]. Call as often as convenient: the executor
  // throttles what it stores and publishes.
  std::function<void(double fraction)> report_progress;
  // True once the run should stop (a user cancelled it, or the server is draining). The
  // engine checks it at least every few tenths of a second of wall time and then throws or
  // returns; whatever it returns after cancellation is discarded.
  std::function<bool()> cancelled;
  // The run's id (0 when the caller has none) and a directory under which an engine that
  // runs external programs (the OpenFOAM tank, docs/cfd.md) makes the run's own work
  // directory (empty: the engine picks one under the system's temporary directory).
  std::int64_t run_id = 0;
  std::filesystem::path work_root{};
};

// What RunEngine::canonicalize throws for a bad spec: what() is the whole message (every
// problem, one per line), field() the dotted path of the first field it names ("wave.tp",
// as the case parser reports it; "spec_json" when the text is not JSON at all).
class SpecError : public std::invalid_argument {
 public:
  SpecError(const std::string& message, std::string field)
      : std::invalid_argument(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

// One edit that makes a variant of a base spec (a sweep value, a phase twin): the field as a
// JSON pointer ("/wave/tp"), its new value as JSON text, and what asked for it, for messages
// ("tp_s[1]").
struct SpecEdit {
  std::string pointer;
  std::string value_json;
  std::string origin;
};

// What a run will cost, estimated from its canonical spec before it is queued (admission:
// ServiceOptions::max_run_samples, max_run_bytes).
struct RunEstimate {
  std::int64_t samples = 0;  // output samples over all channels
  double bytes = 0.0;        // estimated peak memory [B]
  double seconds = 0.0;      // estimated CPU time [s]
  // How the samples and the bytes come about, naming the spec fields that set them
  // ("duration 2000 s x output_rate_hz 2000 Hz = 4000001 samples x 35 channels"), and the
  // field to name first in a refusal of each.
  std::string samples_detail;
  std::string samples_field;
  std::string bytes_detail;
  std::string bytes_field;
};

// Runs one canonical spec (JSON text). Called concurrently from every executor worker, so
// implementations must be safe for concurrent calls.
class RunEngine {
 public:
  virtual ~RunEngine() = default;
  // Validates a spec before it is queued and returns the engine's canonical text of it
  // (defaults explicit, keys sorted: equal cases give equal text, the result-reuse key).
  // The input already has sorted keys and no whitespace. Throws std::invalid_argument whose
  // message names the field, its value and what is allowed (a SpecError when the engine
  // can say which field).
  virtual std::string canonicalize(const std::string& spec_json) const = 0;
  // The same for a variant of a base spec (sorted keys, no whitespace) with edits applied.
  // The engine lets the fields its schema derives follow the edits (docs/cases.md: a swept
  // Tp gets the band of that Tp) and names both the edit and the field when an edit
  // conflicts with a field the base fixes. The default applies the edits to the JSON as it
  // is and calls canonicalize.
  virtual std::string canonicalize_variant(const std::string& base_spec_json,
                                           const std::vector<SpecEdit>& edits) const;
  // The cost of a canonical spec (as canonicalize returned it). The default: nothing known
  // (samples 0, bytes 0), which every budget admits.
  virtual RunEstimate estimate(const std::string& canonical_spec_json) const;
  // Runs the spec. Throws (any exception) on failure: the run is FAILED with the message.
  virtual RunOutput run(const std::string& canonical_spec_json, const RunContext& context) = 0;
  // Version of the engine's physics; part of the result-reuse key with the spec.
  virtual std::string version() const = 0;
  // The version a run of this canonical spec is stored with (the reuse key's): an engine
  // with a second solver for some specs (the OpenFOAM tank, docs/cfd.md) names that
  // solver's version too. The default: version() for every spec.
  virtual std::string version_of(const std::string& canonical_spec_json) const {
    (void)canonical_spec_json;
    return version();
  }
};

// One member of a completed pair or four-phase set, as handed to the analyzer.
struct PhaseMember {
  std::int64_t run_id = 0;
  // Phase shift psi [deg]: 0, 180 for pairs; 0, 90, 180, 270 for four-phase sets.
  double phase_deg = 0.0;
  RunSource source = RunSource::kSimulated;
  std::string spec_json;
  std::vector<Channel> channels;
};

// What a decomposition produced: the parts as channels ("surge.odd", "eta.WG3.h2", ...)
// and the summary metrics as a JSON object.
struct DecompositionOutput {
  std::vector<Channel> parts;
  std::string summary_json = "{}";
};

// Decomposes a completed pair ([0, 180]) or four-phase set ([0, 90, 180, 270]) into its
// harmonic parts (docs/analysis.md). Members arrive sorted by phase. Called from
// executor workers, possibly concurrently. Throws on failure (the decomposition is then
// FAILED with the message).
class PairAnalyzer {
 public:
  virtual ~PairAnalyzer() = default;
  virtual DecompositionOutput analyze(const std::vector<PhaseMember>& members) = 0;
  virtual std::string version() const = 0;
};

}  // namespace basintwin::server

namespace basintwin::server {

// A one-sided amplitude spectrum of one channel, bins f0_hz + k df_hz.
struct SpectrumOutput {
  std::string channel;
  double df_hz = 0.0;
  double f0_hz = 0.0;
  // [unit of the channel], bins 0 .. up to the requested highest frequency.
  std::vector<double> amplitude;
  // The window applied before the transform ("rectangular").
  std::string window;
  // Samples transformed.
  std::int64_t record_samples = 0;
};

// How a compared series differs from its reference (same sampling, same length).
struct ComparisonOutput {
  double nrmse = 0.0;               // rms(other - reference) / rms(reference) at zero lag [-]
  double correlation = 0.0;         // Pearson correlation at zero lag [-]
  double peak_ratio = 0.0;          // max|other| / max|reference| [-]
  double lag_s = 0.0;               // lag of best correlation [s]; > 0 when other is late
  double correlation_at_lag = 0.0;  // Pearson correlation of the overlap at that lag [-]
  double reference_peak = 0.0;      // max|reference| [unit of the channel]
  double other_peak = 0.0;          // max|other| [unit of the channel]
  double rms_difference = 0.0;      // rms(other - reference) at zero lag [unit of the channel]
};

// Signal analysis and the CSV format of stored channels (engine/analysis and engine/io in
// the shipped server). Called from request threads, possibly concurrently.
class SeriesAnalyzer {
 public:
  virtual ~SeriesAnalyzer() = default;
  // Compares `other` with `reference`, sampled alike at dt [s]. Throws std::invalid_argument
  // when they cannot be compared (a reference of zero RMS, a non-finite sample).
  virtual ComparisonOutput compare(std::span<const double> other, std::span<const double> reference,
                                   double dt) const = 0;
  // `series` at the count times start + i dt [s], linear between its samples and held at
  // its end samples outside its span; a time on one of its samples (to 1e-9 of a step) takes
  // that sample exactly, so equal grids compare sample for sample.
  virtual std::vector<double> resample(const Channel& series, double start, double dt,
                                       std::int64_t count) const = 0;
  // A record in the project's CSV format (time first, uniformly sampled; docs/cases.md) as
  // channels. Throws std::invalid_argument naming the line and column of what is wrong.
  virtual std::vector<Channel> read_csv(std::string_view text) const = 0;
  // The amplitude spectrum of the channel up to max_frequency_hz (0: up to Nyquist),
  // normalised so that a sinusoid of amplitude a at a bin frequency shows as a. Throws
  // std::invalid_argument for a channel it cannot transform.
  virtual SpectrumOutput spectrum(const Channel& channel, double max_frequency_hz) const = 0;
  // The unit of a channel by its name: "m", "deg", "N" or "N m" (docs/conventions.md), ""
  // for a name of no known unit.
  virtual std::string unit(std::string_view channel) const = 0;
  // Which of the channels are round-off beside the others of their unit, by their peaks
  // [channel unit] (one per channel): the decomposition summary's `negligible` rule.
  virtual std::vector<bool> negligible(const std::vector<std::string>& channels,
                                       const std::vector<double>& peaks) const = 0;
  // How many samples spectrum() transforms of a record of n samples (<= n).
  virtual std::int64_t spectrum_samples(std::int64_t n) const = 0;
};

}  // namespace basintwin::server
