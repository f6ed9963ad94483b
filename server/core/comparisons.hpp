// Comparisons: two runs channel by channel (CompareRuns), or two decompositions part by part
// (CompareDecompositions), over their common time span on the reference's grid, the other
// record resampled linearly there (SeriesAnalyzer::resample), with the metrics, units and
// the negligible rule of the SeriesAnalyzer.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "server/core/interfaces.hpp"
#include "server/core/results.hpp"

namespace basintwin::server {

// Two runs compared channel by channel over their common time span (CompareRuns).
struct CompareRequest {
  // The reference (e.g. the measured run) and the run compared with it (e.g. a simulation).
  std::int64_t run_a = 0;
  std::int64_t run_b = 0;
  // Empty: every channel both runs have, in run_a's order.
  std::vector<std::string> channels = {};
  // Window [s] within the common span; unset: the whole common span.
  std::optional<double> from_s = {};
  std::optional<double> to_s = {};
};
struct ChannelComparison {
  std::string channel;
  ComparisonOutput metrics;
  // The channel's unit ("m", "deg", "N", "N m"; "" when unknown), and whether the channel is
  // round-off in both runs beside the other compared channels of its unit (the sway of a
  // unidirectional case): its ratios (NRMSE, correlation, lag) are then ratios of round-off.
  std::string unit;
  bool negligible = false;
  // Samples compared (run_a's samples in the window) and the window's first and last
  // sample times [s].
  std::int64_t samples = 0;
  double start_time_s = 0.0;
  double end_time_s = 0.0;
};

// Two decomposed groups compared part by part (CompareDecompositions): a is the reference
// (e.g. a measured pair), b the one compared with it (e.g. the simulated pair).
struct DecompositionCompareRequest {
  std::int64_t batch_a = 0;
  int group_a = 0;
  std::int64_t batch_b = 0;
  int group_b = 0;
  // Part names ("surge.odd"); empty: every part both have, in a's order.
  std::vector<std::string> parts = {};
  // Window [s] within the common span; unset: the whole common span.
  std::optional<double> from_s = {};
  std::optional<double> to_s = {};
  // Return the series (a, b interpolated on a's grid, b - a), every decimation-th sample.
  bool include_series = false;
  int decimation = 1;
};
struct PartComparison {
  // "surge.odd", "surge", "odd".
  std::string part;
  std::string channel;
  std::string kind;
  ChannelComparison comparison;
  // The returned series' time base [s] (after decimation) and the series [channel unit].
  double start_time_s = 0.0;
  double dt_s = 0.0;
  std::vector<double> a = {};
  std::vector<double> b = {};
  std::vector<double> difference = {};
};
// Most samples over all series of one CompareDecompositions response (a, b, difference).
inline constexpr std::int64_t kMaxComparisonSeriesSamples = 262144;

class Comparisons {
 public:
  Comparisons(Results& results, const SeriesAnalyzer* series)
      : results_(results), series_(series) {}

  // Compares run_b with run_a (the reference) per channel on run_a's sampling grid: run_b
  // is linearly interpolated at run_a's sample times within the common time span (and the
  // window). FAILED_PRECONDITION when the runs share no time span or no channel.
  std::vector<ChannelComparison> compare_runs(const CompareRequest& request);
  // Compares decomposition b with decomposition a part by part, each part exactly as
  // compare_runs compares a channel. Errors as get_decomposition for either group;
  // FAILED_PRECONDITION when they share no part or no span; INVALID_ARGUMENT naming
  // decimation or parts when the series would pass kMaxComparisonSeriesSamples.
  std::vector<PartComparison> compare_decompositions(const DecompositionCompareRequest& request);

 private:
  // A channel compared, with the two series on a's grid (kept only when asked for).
  struct ComparedSeries {
    ChannelComparison comparison;
    double dt = 0.0;
    std::vector<double> reference = {};
    std::vector<double> other = {};
  };
  ComparedSeries compare_channel(const Channel& a, const Channel& b, const std::string& name,
                                 const std::string& a_name, const std::string& b_name,
                                 const std::optional<double>& from_s,
                                 const std::optional<double>& to_s, bool keep_series) const;
  // Marks the comparisons whose channel is round-off beside the others of its unit, by the
  // larger of the two peaks (a channel real in either record is not round-off).
  void mark_negligible(const std::vector<std::string>& names,
                       std::vector<ChannelComparison*> comparisons) const;

  Results& results_;
  const SeriesAnalyzer* series_;
};

}  // namespace basintwin::server
