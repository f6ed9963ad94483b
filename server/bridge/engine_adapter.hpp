// The real engine and analysis behind the service core's injected interfaces: what
// `basintwin-server serve` runs. The core knows specs only as JSON text; here they become
// cases (engine/cases), runs (engine/sim) and decompositions (engine/analysis).
#pragma once

#include <memory>
#include <string>

#include "engine/cases/catalog.hpp"
#include "server/core/catalog_source.hpp"
#include "server/core/interfaces.hpp"

namespace basintwin::server {

// RunEngine over engine/sim: canonicalize validates a spec with the case rules
// (docs/cases.md) against the catalogue's basins and returns its canonical text; run runs
// it through sim::run_case (wave-only, or coupled with the case's floater), or, for a case
// with solver "openfoam", in the OpenFOAM tank (server/cfd, docs/cfd.md).
class CaseEngine final : public RunEngine {
 public:
  explicit CaseEngine(const cases::Catalog& catalog);
  std::string canonicalize(const std::string& spec_json) const override;
  // The base's fields that were fixed (cases::explicit_fields against the catalogue) with
  // the edits applied, parsed: the derived fields follow (cases::parse_with_overrides).
  std::string canonicalize_variant(const std::string& base_spec_json,
                                   const std::vector<SpecEdit>& edits) const override;
  // sim::estimate_cost of the case, with the fields that set each part named.
  RunEstimate estimate(const std::string& canonical_spec_json) const override;
  RunOutput run(const std::string& canonical_spec_json, const RunContext& context) override;
  std::string version() const override;
  // A tank case's (solver "openfoam"): the engine's version and the tank generator's
  // revision (basintwin::cfd::tank_engine_version); every other case's: version().
  std::string version_of(const std::string& canonical_spec_json) const override;

 private:
  const cases::Catalog& catalog_;
};

// PairAnalyzer over engine/analysis: two-phase ([0, 180]) or four-phase ([0, 90, 180, 270])
// decomposition of every channel the members share, default cut-off (fp of the first wave
// gauge's odd part), summary metrics as the offline `decompose --summary` writes them.
class HarmonicAnalyzer final : public PairAnalyzer {
 public:
  DecompositionOutput analyze(const std::vector<PhaseMember>& members) override;
  std::string version() const override;
};

// The engine's catalogue as the CaseCatalog service's source.
class EngineCatalogSource final : public CatalogSource {
 public:
  explicit EngineCatalogSource(const cases::Catalog& catalog);
  std::vector<CaseSummary> list() const override;
  std::optional<CatalogCase> get(const std::string& name) const override;
  std::string names() const override;
  ValidatedCase validate(const std::string& spec_json) const override;

 private:
  const cases::Catalog& catalog_;
};

// SeriesAnalyzer over engine/analysis and engine/io: amplitude_spectrum with the
// rectangular window (docs/analysis.md; a sinusoid of amplitude a at a bin frequency shows
// as a); a record whose length n makes the FFT slow (n times its largest prime factor above
// 5e7) is shortened at its end to the nearest length with no prime factor above 5.
// compare_series for comparisons, resample_linear to set two grids side by side; parse_csv and
// uniform_step for CSV records, whose every sample must be finite (as the gRPC upload requires).
class AnalysisSeriesAnalyzer final : public SeriesAnalyzer {
 public:
  ComparisonOutput compare(std::span<const double> other, std::span<const double> reference,
                           double dt) const override;
  std::vector<double> resample(const Channel& series, double start, double dt,
                               std::int64_t count) const override;
  std::vector<Channel> read_csv(std::string_view text) const override;
  SpectrumOutput spectrum(const Channel& channel, double max_frequency_hz) const override;
  // io::channel_unit; analysis::negligible_channels with the summary's default fraction.
  std::string unit(std::string_view channel) const override;
  std::vector<bool> negligible(const std::vector<std::string>& channels,
                               const std::vector<double>& peaks) const override;
  std::int64_t spectrum_samples(std::int64_t n) const override;
};

// A case's catalogue row (its derived columns computed by engine/cases).
CaseSummary case_summary(const cases::CaseSpec& spec);

}  // namespace basintwin::server
