// Cost of the analysis on one basin record set: 60 s at 200 Hz (12,000 samples, or 12,001 with
// both end points, the common length), 30 channels.
// A crest/trough pair and a four-phase set of weakly nonlinear focused-group records
// (engine/analysis/test_signals.hpp); decomposition (odd/even, sub/super split, h0..h3),
// amplitude spectra of every part, the summary metrics, and parsing the CSV of one record.
#include <benchmark/benchmark.h>

#include <map>
#include <string>
#include <vector>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/fft_detail.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/analysis/spectral.hpp"
#include "engine/analysis/test_signals.hpp"
#include "engine/io/csv.hpp"

namespace ba = basintwin::analysis;
namespace bat = basintwin::analysis::testing;
namespace bio = basintwin::io;

namespace {

constexpr std::size_t kChannels = 30;
constexpr double kDt = 0.005;

bio::TimeSeriesTable record(double psi, std::size_t n) {
  const auto g = bat::gaussian_group(0.5, 0.05, 0.3, 0.7, 1.0 / 240.0, 0.05, 30.0);
  const auto z = bat::analytic_record(g, psi, n, kDt);
  bio::TimeSeriesTable t;
  for (std::size_t j = 0; j < n; ++j) t.time.push_back(j * kDt);
  for (std::size_t c = 0; c < kChannels; ++c) {
    t.channels.push_back(c == 0 ? "eta.WG9" : "ch" + std::to_string(c));
    t.columns.push_back(bat::weakly_nonlinear(z, 0.0, 0.1 * static_cast<double>(c), 0.05));
  }
  return t;
}

const std::vector<bio::TimeSeriesTable>& records(std::size_t n) {
  static std::map<std::size_t, std::vector<bio::TimeSeriesTable>> cache;
  auto& r = cache[n];
  if (r.empty()) {
    for (double psi : {0.0, 90.0, 180.0, 270.0}) r.push_back(record(psi, n));
  }
  return r;
}

}  // namespace

// Pair decomposition; arg = record length (12000 is 2-3-5; 12001, with both end points,
// goes through the padded FFT path).
static void BM_DecomposePair30Channels(benchmark::State& state) {
  const auto& r = records(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto d = ba::decompose_pair({"A", &r[0]}, {"B", &r[2]});
    benchmark::DoNotOptimize(d.channels.data());
  }
}
BENCHMARK(BM_DecomposePair30Channels)->Arg(12000)->Arg(12001)->Unit(benchmark::kMillisecond);

// The same with DecomposeOptions::threads = arg 1 (wall time is what counts: UseRealTime);
// arg 0 = record length.
static void BM_DecomposePair30ChannelsThreads(benchmark::State& state) {
  const auto& r = records(static_cast<std::size_t>(state.range(0)));
  ba::DecomposeOptions options;
  options.threads = static_cast<int>(state.range(1));
  for (auto _ : state) {
    auto d = ba::decompose_pair({"A", &r[0]}, {"B", &r[2]}, options);
    benchmark::DoNotOptimize(d.channels.data());
  }
}
BENCHMARK(BM_DecomposePair30ChannelsThreads)
    ->Args({12000, 1})
    ->Args({12000, 2})
    ->Args({12001, 1})
    ->Args({12001, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The sub/super split filter of one 12,001-sample channel (padded to 12,288) by the FFT
// (arg 1 = 0) or by the direct low-bin sums (arg 1 = 1); arg 0 = cut-off in 0.01 Hz, with the
// default transition (0.75 .. 1.25 of it): 25 -> 20 bins, 50 -> 39 bins (the records' fp).
static void BM_SplitFilter12001(benchmark::State& state) {
  namespace bd = basintwin::analysis::detail;
  const auto& x = records(12001)[0].columns[0];
  const double cutoff = 0.01 * static_cast<double>(state.range(0));
  const ba::LowPassGain gain{cutoff, 0.5 * cutoff};
  const bd::RealGainFilter filter(
      x.size(), kDt, gain, gain.support_hz(),
      state.range(1) == 1 ? bd::RealGainFilter::Path::kDirect : bd::RealGainFilter::Path::kFft);
  std::vector<double> sub(x.size()), super(x.size());
  for (auto _ : state) {
    filter.apply(x, sub, super.data());
    benchmark::DoNotOptimize(sub.data());
  }
  state.counters["bins"] = static_cast<double>(filter.bins());
}
BENCHMARK(BM_SplitFilter12001)
    ->Args({25, 0})
    ->Args({25, 1})
    ->Args({50, 0})
    ->Args({50, 1})
    ->Unit(benchmark::kMicrosecond);

static void BM_DecomposeFourPhase30Channels(benchmark::State& state) {
  const auto& r = records(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto d = ba::decompose_four_phase({"0", &r[0]}, {"90", &r[1]}, {"180", &r[2]}, {"270", &r[3]});
    benchmark::DoNotOptimize(d.channels.data());
  }
}
BENCHMARK(BM_DecomposeFourPhase30Channels)->Arg(12000)->Arg(12001)->Unit(benchmark::kMillisecond);

// Amplitude spectra of the four two-phase parts of 30 channels (120 spectra).
static void BM_SpectraOfPairParts30Channels(benchmark::State& state) {
  const auto& r = records(12000);
  const auto d = ba::decompose_pair({"A", &r[0]}, {"B", &r[2]});
  for (auto _ : state) {
    for (const auto& c : d.channels) {
      for (const auto* part : {&c.odd, &c.even, &c.even_sub, &c.even_super}) {
        auto s = ba::amplitude_spectrum(*part, d.dt);
        benchmark::DoNotOptimize(s.amplitude.data());
      }
    }
  }
}
BENCHMARK(BM_SpectraOfPairParts30Channels)->Unit(benchmark::kMillisecond);

// Summary metrics (peaks, envelopes, free-packet search) of a 30-channel pair; arg = length.
static void BM_SummaryOfPair30Channels(benchmark::State& state) {
  const auto& r = records(static_cast<std::size_t>(state.range(0)));
  const auto d = ba::decompose_pair({"A", &r[0]}, {"B", &r[2]});
  for (auto _ : state) {
    auto s = ba::summarize(d);
    benchmark::DoNotOptimize(s.data());
  }
}
BENCHMARK(BM_SummaryOfPair30Channels)->Arg(12000)->Arg(12001)->Unit(benchmark::kMillisecond);

// Parsing and formatting one 30-channel, 12,000-row CSV (about 13 MB).
static void BM_ParseCsv30Channels(benchmark::State& state) {
  const std::string text = bio::format_csv(records(12000)[0]);
  for (auto _ : state) {
    auto t = bio::parse_csv(text, "bench.csv");
    benchmark::DoNotOptimize(t.columns.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(text.size()));
}
BENCHMARK(BM_ParseCsv30Channels)->Unit(benchmark::kMillisecond);

static void BM_FormatCsv30Channels(benchmark::State& state) {
  const auto& t = records(12000)[0];
  for (auto _ : state) {
    auto s = bio::format_csv(t);
    benchmark::DoNotOptimize(s.data());
  }
}
BENCHMARK(BM_FormatCsv30Channels)->Unit(benchmark::kMillisecond);
