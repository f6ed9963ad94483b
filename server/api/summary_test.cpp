// The typed DecompositionSummary read from the summary JSON the server stores. Source of
// truth: the producer itself, engine/analysis summarize() through server/bridge's
// summary_json(), on a synthetic pair whose parts are known in closed form (crest
// a cos(w t) + b cos(2 w t) + c, trough -a cos(w t) + b cos(2 w t) + c: odd = a cos(w t),
// even = b cos(2 w t) + c; docs/analysis.md). Every number must come through the JSON text
// and the typed message bit for bit (the JSON writer prints doubles in their shortest
// round-trip form), NaN as NaN, a meaningless ratio as absent. Also: summaries of earlier
// versions and of other shapes are read leniently.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "server/api/summary.hpp"
#include "server/bridge/summary_json.hpp"

namespace basintwin::server {
namespace {

// Crest or trough record of a wave gauge and a surge channel, and a sway of round-off.
io::TimeSeriesTable member(double sign) {
  constexpr double kDt = 0.01;
  constexpr std::size_t kSamples = 2001;
  constexpr double kOmega = 2.0 * std::numbers::pi * 0.5;  // 0.5 Hz
  io::TimeSeriesTable t;
  t.channels = {"eta.WG1", "surge", "sway"};
  t.columns.assign(3, std::vector<double>(kSamples));
  for (std::size_t i = 0; i < kSamples; ++i) {
    const double time = static_cast<double>(i) * kDt;
    t.time.push_back(time);
    // A focused group: a Gaussian envelope around 10 s.
    const double envelope = std::exp(-std::pow((time - 10.0) / 2.0, 2));
    t.columns[0][i] =
        envelope * (sign * 0.05 * std::cos(kOmega * time) + 0.004 * std::cos(2.0 * kOmega * time));
    t.columns[1][i] = 0.3 + envelope * (sign * 0.02 * std::cos(kOmega * time) + 0.01);
    t.columns[2][i] = 1e-17 * sign * envelope;
  }
  return t;
}

TEST(DecompositionSummary, TheTypedSummaryCarriesWhatTheAnalysisComputed) {
  const io::TimeSeriesTable crest = member(1.0);
  const io::TimeSeriesTable trough = member(-1.0);
  const std::vector<analysis::PhaseMember> members{{"run 1", &crest}, {"run 2", &trough}};
  const analysis::Decomposition d = analysis::decompose(members, {});
  const auto summaries = analysis::summarize(d);
  nlohmann::json stored = summary_json(d, summaries);
  stored["skipped_channels"] = std::vector<std::string>{"paddle.stroke"};

  v1::DecompositionSummary typed;
  summary_from_json(stored.dump(), &typed);
  EXPECT_FALSE(typed.four_phase());
  EXPECT_EQ(typed.dt_s(), d.dt);
  EXPECT_EQ(typed.samples(), static_cast<std::int64_t>(d.time.size()));
  EXPECT_EQ(typed.filter().cutoff_hz(), d.filter.cutoff_hz);
  EXPECT_EQ(typed.filter().peak_frequency_hz(), d.peak_frequency_hz);
  EXPECT_EQ(typed.filter().peak_frequency_source(), d.peak_frequency_source);
  ASSERT_EQ(typed.members_size(), 2);
  EXPECT_EQ(typed.members(1).name(), "run 2");
  ASSERT_EQ(typed.skipped_channels_size(), 1);

  ASSERT_EQ(typed.channels_size(), static_cast<int>(summaries.size()));
  for (std::size_t c = 0; c < summaries.size(); ++c) {
    const auto& want = summaries[c];
    const auto& got = typed.channels(static_cast<int>(c));
    SCOPED_TRACE(want.channel);
    EXPECT_EQ(got.channel(), want.channel);
    EXPECT_EQ(got.complete(), want.complete);
    EXPECT_EQ(got.baseline(), want.baseline);
    EXPECT_EQ(got.negligible(), want.negligible);
    // In the analysis's part order, although the JSON object sorts its keys.
    ASSERT_EQ(got.parts_size(), static_cast<int>(want.parts.size()));
    for (std::size_t p = 0; p < want.parts.size(); ++p) {
      const auto& wp = want.parts[p];
      const auto& gp = got.parts(static_cast<int>(p));
      EXPECT_EQ(gp.part(), wp.part);
      EXPECT_EQ(gp.valid(), wp.peak.valid);
      EXPECT_EQ(gp.peak(), wp.peak.peak) << wp.part;
      EXPECT_EQ(gp.reference(), wp.peak.reference) << wp.part;
      EXPECT_EQ(gp.value_at_peak(), wp.peak.value) << wp.part;
      EXPECT_EQ(gp.time_s(), wp.peak.time) << wp.part;
      EXPECT_EQ(gp.has_ratio_to_odd(), std::isfinite(wp.peak.ratio_to_odd)) << wp.part;
      if (gp.has_ratio_to_odd()) {
        EXPECT_EQ(gp.ratio_to_odd(), wp.peak.ratio_to_odd) << wp.part;
      }
    }
    const auto& packet = got.free_superharmonic_packet();
    EXPECT_EQ(packet.found(), want.free_packet.found);
    EXPECT_EQ(packet.has_arrival_time_s(), want.free_packet.found);
    EXPECT_EQ(packet.group_time_s(), want.free_packet.group_time);
  }
  // The closed form: odd peak 0.05 m (at the envelope's centre, where cos(w t) = 1), the
  // surge's baseline its 0.3 m offset, the sway round-off beside the surge (no ratios).
  EXPECT_NEAR(typed.channels(0).parts(0).peak(), 0.05, 1e-6);
  EXPECT_NEAR(typed.channels(1).baseline(), 0.3, 1e-9);
  EXPECT_EQ(typed.channels(0).unit(), "m");
  EXPECT_TRUE(typed.channels(2).negligible());
  for (const auto& p : typed.channels(2).parts()) EXPECT_FALSE(p.has_ratio_to_odd()) << p.part();
  EXPECT_FALSE(typed.channels(1).negligible());
  EXPECT_TRUE(typed.channels(1).parts(0).has_ratio_to_odd());
}

TEST(DecompositionSummary, NullsAreNaNOrAbsentAndEarlierShapesReadLeniently) {
  v1::DecompositionSummary typed;
  // A summary of an earlier version: no unit, negligible or baseline; a part with no peak;
  // a NaN written as null.
  summary_from_json(R"({"dt_s": 0.005, "samples": 10, "channels": [{"channel": "surge",
      "complete": false, "message": "NaN in run 3",
      "parts": {"odd": {"peak": 0.1, "reference": 0.0, "value_at_peak": null,
                        "time_s": 3.0, "ratio_to_odd": null, "nan_count": 4},
                "even": null},
      "free_superharmonic_packet": {"found": false, "arrival_time_s": null,
                                    "group_time_s": 12.5}}]})",
                    &typed);
  ASSERT_EQ(typed.channels_size(), 1);
  const auto& c = typed.channels(0);
  EXPECT_EQ(c.unit(), "");
  EXPECT_FALSE(c.negligible());
  EXPECT_EQ(c.baseline(), 0.0);
  EXPECT_FALSE(c.complete());
  EXPECT_EQ(c.message(), "NaN in run 3");
  ASSERT_EQ(c.parts_size(), 2);
  EXPECT_EQ(c.parts(0).part(), "odd");
  EXPECT_TRUE(c.parts(0).valid());
  EXPECT_TRUE(std::isnan(c.parts(0).value_at_peak()));
  EXPECT_FALSE(c.parts(0).has_ratio_to_odd());
  EXPECT_EQ(c.parts(0).nan_count(), 4);
  EXPECT_EQ(c.parts(1).part(), "even");
  EXPECT_FALSE(c.parts(1).valid());
  EXPECT_FALSE(c.free_superharmonic_packet().has_arrival_time_s());
  EXPECT_EQ(c.free_superharmonic_packet().group_time_s(), 12.5);

  // Not JSON, not an object, or another analyzer's own shape (the test bed's): empty.
  for (const std::string text : {"", "not json", "[1, 2]", R"({"eta": {"odd_peak": 1}})"}) {
    summary_from_json(text, &typed);
    EXPECT_EQ(typed.channels_size(), 0) << text;
    EXPECT_EQ(typed.dt_s(), 0.0) << text;
  }
}

}  // namespace
}  // namespace basintwin::server
