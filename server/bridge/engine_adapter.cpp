#include "server/bridge/engine_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/analysis/resample.hpp"
#include "engine/analysis/spectral.hpp"
#include "engine/cases/derived.hpp"
#include "engine/cases/explicit_fields.hpp"
#include "engine/cfd/case_tank.hpp"
#include "engine/io/channels.hpp"
#include "engine/io/csv.hpp"
#include "engine/sim/run.hpp"
#include "engine/sim/run_cost.hpp"
#include "server/bridge/summary_json.hpp"
#include "server/cfd/tank_runner.hpp"
#include "server/core/errors.hpp"
#include "server/core/spec.hpp"

namespace basintwin::server {
namespace {

// Bump when the decomposition's numbers change (part of what a stored decomposition says
// about how it was made).
constexpr const char* kAnalysisVersion = "basintwin-analysis 1";

// The field a form should mark for a parse result's first error: the case parser's dotted
// path, or "spec_json" when the text as a whole is wrong (not JSON, not an object).
std::string first_field(const cases::ParseResult<cases::CaseSpec>& parsed) {
  if (parsed.errors.empty()) return "spec_json";
  const std::string& field = parsed.errors.front().field;
  return field.empty() || field == "(document)" ? "spec_json" : field;
}

cases::CaseSpec parse_or_throw(const cases::Catalog& catalog, const std::string& json) {
  auto parsed = catalog.parse(json);
  if (!parsed.ok()) throw SpecError(parsed.message(), first_field(parsed));
  return *parsed.value;
}

io::TimeSeriesTable to_table(const PhaseMember& member) {
  io::TimeSeriesTable table;
  if (member.channels.empty()) {
    throw std::invalid_argument("run " + std::to_string(member.run_id) + " has no channels");
  }
  const Channel& first = member.channels.front();
  table.time.resize(first.values.size());
  for (std::size_t i = 0; i < table.time.size(); ++i) {
    table.time[i] = first.start_time + static_cast<double>(i) * first.dt;
  }
  for (const auto& c : member.channels) {
    if (c.values.size() != first.values.size() || c.dt != first.dt ||
        c.start_time != first.start_time) {
      throw std::invalid_argument("run " + std::to_string(member.run_id) + ": channel " + c.name +
                                  " is sampled differently from " + first.name +
                                  " (a run's channels must share start time, dt and length)");
    }
    table.channels.push_back(c.name);
    table.columns.push_back(c.values);
  }
  return table;
}

}  // namespace

CaseEngine::CaseEngine(const cases::Catalog& catalog) : catalog_(catalog) {}

std::string CaseEngine::canonicalize(const std::string& spec_json) const {
  return cases::canonical_text(parse_or_throw(catalog_, spec_json));
}

std::string CaseEngine::canonicalize_variant(const std::string& base_spec_json,
                                             const std::vector<SpecEdit>& edits) const {
  const nlohmann::json base = nlohmann::json::parse(base_spec_json, nullptr, false);
  if (base.is_discarded() || !base.is_object()) return canonicalize(base_spec_json);
  std::vector<cases::FieldOverride> overrides;
  for (const auto& edit : edits) {
    overrides.push_back(
        {field_path(edit.pointer), nlohmann::json::parse(edit.value_json), edit.origin});
  }
  const auto parsed = cases::parse_with_overrides(base, overrides, catalog_);
  if (!parsed.ok()) throw SpecError(parsed.message(), first_field(parsed));
  return cases::canonical_text(*parsed.value);
}

RunEstimate CaseEngine::estimate(const std::string& canonical_spec_json) const {
  const cases::CaseSpec spec = parse_or_throw(catalog_, canonical_spec_json);
  const sim::RunCost cost = sim::estimate_cost(spec);
  RunEstimate out;
  out.samples = cost.samples;
  out.bytes = cost.bytes;
  out.seconds = cost.seconds;
  out.samples_field = spec.output_rate_hz > 200.0 ? "output_rate_hz" : "duration";
  out.samples_detail = "duration " + format_number(spec.duration) + " s x output_rate_hz " +
                       format_number(spec.output_rate_hz) +
                       " Hz = " + std::to_string(cost.samples_per_channel) +
                       " samples in each of " + std::to_string(cost.channels) +
                       " channels; change duration, output_rate_hz or gauges";
  const bool output_larger = cost.output_bytes >= cost.wave_bytes;
  out.bytes_field = output_larger         ? out.samples_field
                    : cost.directions > 1 ? "wave.n_directions"
                                          : "wave.n_frequencies";
  out.bytes_detail = "output " + sim::format_bytes(cost.output_bytes) +
                     " from duration, output_rate_hz and gauges; wave field " +
                     sim::format_bytes(cost.wave_bytes) + " from " +
                     std::to_string(cost.components) + " components (wave.n_frequencies " +
                     std::to_string(cost.frequencies) + " x wave.n_directions " +
                     std::to_string(cost.directions) +
                     ", the count following duration unless fixed); change " +
                     (output_larger ? "duration or output_rate_hz"
                                    : "duration, wave.n_frequencies or wave.n_directions");
  return out;
}

RunOutput CaseEngine::run(const std::string& canonical_spec_json, const RunContext& context) {
  const cases::CaseSpec spec = parse_or_throw(catalog_, canonical_spec_json);
  if (spec.solver.kind == cases::SolverKind::kOpenFoam) {
    // The OpenFOAM tank, a separate program driven by this engine's paddle signal. The run's
    // version is the engine's and the tank generator's (version_of, the reuse key's) and its
    // spec names the solver and its settings.
    return cfd::run_tank(spec, context);
  }
  sim::RunControl control;
  control.progress = context.report_progress;
  control.cancelled = context.cancelled;
  const sim::RunOutput run = sim::run_case(spec, control);
  RunOutput out;
  out.engine_version = run.engine_version;
  for (const auto& channel : run.channels) {
    out.channels.push_back(Channel{channel.name, run.start_time, run.dt, channel.samples});
  }
  return out;
}

std::string CaseEngine::version() const { return sim::engine_version(); }

std::string CaseEngine::version_of(const std::string& canonical_spec_json) const {
  const cases::CaseSpec spec = parse_or_throw(catalog_, canonical_spec_json);
  return spec.solver.kind == cases::SolverKind::kOpenFoam ? basintwin::cfd::tank_engine_version()
                                                          : version();
}

DecompositionOutput HarmonicAnalyzer::analyze(const std::vector<PhaseMember>& members) {
  if (members.size() != 2 && members.size() != 4) {
    throw std::invalid_argument("a decomposition needs 2 or 4 members, got " +
                                std::to_string(members.size()));
  }
  std::vector<io::TimeSeriesTable> tables;
  tables.reserve(members.size());
  for (const auto& m : members) tables.push_back(to_table(m));

  // Channels every member has, in the first member's order (a measured record may carry
  // channels its simulated twin lacks). One thread (DecomposeOptions::threads = 1): the server
  // runs runs side by side on its 2 cores, and a second decomposition thread starts cold (its
  // FFT plans and buffers are built afresh each call), so on the 2-core machine it was slower
  // than one (bench/RESULTS.md, "Analysis at the real record length").
  analysis::DecomposeOptions options;
  std::vector<std::string> skipped;
  for (const auto& name : tables.front().channels) {
    const bool everywhere =
        std::all_of(tables.begin(), tables.end(),
                    [&](const io::TimeSeriesTable& t) { return t.find(name).has_value(); });
    (everywhere ? options.channels : skipped).push_back(name);
  }
  if (options.channels.empty()) {
    throw std::invalid_argument("the members share no channel: nothing to decompose");
  }
  std::vector<analysis::PhaseMember> phase_members;
  for (std::size_t i = 0; i < members.size(); ++i) {
    phase_members.push_back({"run " + std::to_string(members[i].run_id), &tables[i]});
  }
  analysis::Decomposition d = analysis::decompose(phase_members, options);

  DecompositionOutput out;
  nlohmann::json summary = summary_json(d, analysis::summarize(d));
  summary["skipped_channels"] = skipped;
  out.summary_json = summary.dump();
  // The parts are moved, not copied: fresh memory costs page faults (about 10 us per 4 KiB
  // page on the project's virtual machines), and 30 channels of 60 s at 200 Hz are 11.5 MB.
  const double dt = d.dt;
  io::TimeSeriesTable parts = std::move(d).parts_table();
  const double start = parts.time.empty() ? 0.0 : parts.time.front();
  for (std::size_t i = 0; i < parts.channels.size(); ++i) {
    out.parts.push_back(Channel{parts.channels[i], start, dt, std::move(parts.columns[i])});
  }
  return out;
}

std::string HarmonicAnalyzer::version() const { return kAnalysisVersion; }

EngineCatalogSource::EngineCatalogSource(const cases::Catalog& catalog) : catalog_(catalog) {}

CaseSummary case_summary(const cases::CaseSpec& c) {
  const auto d = cases::derive(c);
  CaseSummary s;
  s.name = c.name;
  s.family = c.family;
  s.wave_type = cases::to_string(c.wave.type);
  s.hs_m = c.wave.type == cases::WaveType::kRegular ? c.wave.height : c.wave.hs;
  s.eta_peak_m = d.eta_peak;
  s.tp_s = d.period;
  s.phase_deg = c.wave.phase_deg;
  s.spreading_deg = c.wave.spreading_deg;
  s.kp_deep_rad_per_m = d.kp_deep;
  s.kp_finite_rad_per_m = d.kp_finite;
  s.kp_eta_peak = d.kp_eta_peak;
  s.kp_h = d.kp_h;
  s.steepness = d.steepness;
  s.depth_m = c.basin.depth;
  s.focus_time_s = c.wave.type == cases::WaveType::kFocused ? c.wave.focus_time : 0.0;
  return s;
}

std::vector<CaseSummary> EngineCatalogSource::list() const {
  std::vector<CaseSummary> rows;
  for (const auto& c : catalog_.cases()) rows.push_back(case_summary(c));
  return rows;
}

std::optional<CatalogCase> EngineCatalogSource::get(const std::string& name) const {
  const cases::CaseSpec* c = catalog_.find_case(name);
  if (c == nullptr) return std::nullopt;
  CatalogCase out{case_summary(*c), cases::canonical_text(*c), {}};
  if (const auto* document = catalog_.find_case_document(name)) {
    out.explicit_spec_json = document->dump();
  }
  return out;
}

std::string EngineCatalogSource::names() const { return catalog_.case_names(); }

ValidatedCase EngineCatalogSource::validate(const std::string& spec_json) const {
  const auto parsed = catalog_.parse(spec_json);
  if (!parsed.ok()) {
    throw ServiceError(
        ErrorCode::kInvalidArgument,
        parsed.errors.empty() ? "spec_json: the case could not be read" : parsed.message(),
        first_field(parsed));
  }
  return {cases::canonical_text(*parsed.value), parsed.value->name, case_summary(*parsed.value)};
}

ComparisonOutput AnalysisSeriesAnalyzer::compare(std::span<const double> other,
                                                 std::span<const double> reference,
                                                 double dt) const {
  const analysis::Comparison c = analysis::compare_series(other, reference, dt);
  ComparisonOutput out{c.nrmse, c.correlation, c.peak_ratio, c.lag_s, c.correlation_at_lag};
  // The figures behind the ratios, for a table a researcher reads.
  double sum_squares = 0.0;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    out.reference_peak = std::max(out.reference_peak, std::abs(reference[i]));
    out.other_peak = std::max(out.other_peak, std::abs(other[i]));
    sum_squares += (other[i] - reference[i]) * (other[i] - reference[i]);
  }
  out.rms_difference = std::sqrt(sum_squares / static_cast<double>(reference.size()));
  return out;
}

std::vector<double> AnalysisSeriesAnalyzer::resample(const Channel& series, double start, double dt,
                                                     std::int64_t count) const {
  return analysis::resample_linear({series.values, series.start_time, series.dt}, start, dt, count);
}

std::string AnalysisSeriesAnalyzer::unit(std::string_view channel) const {
  return std::string(io::channel_unit(channel));
}

std::vector<bool> AnalysisSeriesAnalyzer::negligible(const std::vector<std::string>& channels,
                                                     const std::vector<double>& peaks) const {
  return analysis::negligible_channels(channels, peaks,
                                       analysis::SummaryOptions{}.negligible_fraction);
}

std::vector<Channel> AnalysisSeriesAnalyzer::read_csv(std::string_view text) const {
  constexpr std::string_view kSource = "upload";
  try {
    const io::TimeSeriesTable table = io::parse_csv(text, kSource);
    const double dt = io::uniform_step(table, kSource);
    std::vector<Channel> channels;
    for (std::size_t c = 0; c < table.channels.size(); ++c) {
      const auto& column = table.columns[c];
      for (std::size_t i = 0; i < column.size(); ++i) {
        if (!std::isfinite(column[i])) {
          // Lines and columns as parse_csv counts them: header on line 1, time in column 1.
          throw io::CsvError(std::string(kSource), i + 2, c + 2,
                             "channel " + table.channels[c] +
                                 ": an empty or nan cell; an upload needs every sample finite");
        }
      }
      channels.push_back(Channel{table.channels[c], table.time.front(), dt, column});
    }
    if (channels.empty()) {
      throw io::CsvError(std::string(kSource), 1, 0, "no channel column after time");
    }
    return channels;
  } catch (const io::CsvError& e) {
    throw std::invalid_argument(e.what());
  }
}

// The analysis transforms any length in O(n log n) (a chirp-z transform for lengths with a
// large prime factor), so the whole record is used.
std::int64_t AnalysisSeriesAnalyzer::spectrum_samples(std::int64_t n) const { return n; }

SpectrumOutput AnalysisSeriesAnalyzer::spectrum(const Channel& channel,
                                                double max_frequency_hz) const {
  const auto n =
      static_cast<std::size_t>(spectrum_samples(static_cast<std::int64_t>(channel.values.size())));
  const analysis::AmplitudeSpectrum s =
      analysis::amplitude_spectrum(std::span<const double>(channel.values.data(), n), channel.dt,
                                   analysis::Window::kRectangular);
  SpectrumOutput out;
  out.channel = channel.name;
  out.df_hz = s.df;
  out.f0_hz = 0.0;
  out.window = "rectangular";
  out.record_samples = static_cast<std::int64_t>(s.record_length);
  std::size_t bins = s.amplitude.size();
  if (max_frequency_hz > 0.0) {
    // The same rule as the core's size check: bins k with k df <= max_frequency_hz.
    bins = std::min(bins, static_cast<std::size_t>(std::floor(max_frequency_hz / s.df + 1e-9)) + 1);
  }
  out.amplitude.assign(s.amplitude.begin(),
                       s.amplitude.begin() + static_cast<std::ptrdiff_t>(bins));
  return out;
}

}  // namespace basintwin::server
