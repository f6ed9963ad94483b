// The path from a case to sampled channels: the case's focus lands where and when it says
// (NewWave: every crest meets at (x0, y0, t0) with elevation A, so a gauge at the focus
// reads A there, to round-off), phase 180 negates the linear field exactly, the channel set
// follows the generation mode, and progress/cancellation behave.
#include <cmath>

#include "engine/cases/catalog.hpp"
#include "engine/sim/wave_run.hpp"
#include "tests/testing/closeness.hpp"

namespace bc = basintwin::cases;
namespace bs = basintwin::sim;

namespace {

// A focused case with a gauge at its focus point.
bc::CaseSpec focus_gauge_case(double phase_deg, bool second_order, const char* generation) {
  nlohmann::json doc = nlohmann::json::parse(R"({
    "name": "focus-check",
    "basin": {"id": "tank", "width": 30, "length": 20, "depth": 3, "hinge_height": 1.5,
              "floater_position": {"x": 7.73, "y": 15},
              "gauges": [{"name": "F", "x": 7.73, "y": 15}, {"name": "U", "x": 3.0, "y": 15}]},
    "wave": {"type": "focused", "hs": 0.218, "tp": 2.245, "focus_amplitude": 0.245,
             "focus_time": 30}, "duration": 60, "output_rate_hz": 50})");
  doc["wave"]["phase_deg"] = phase_deg;
  doc["wave"]["second_order"] = second_order;
  doc["wave"]["generation"] = generation;
  auto parsed = bc::Catalog::builtin().parse(doc.dump());
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

}  // namespace

TEST(WaveRun, LinearGroupFocusesToAAtTheFocusPointAndTime) {
  const auto out = bs::run_wave_only(focus_gauge_case(0.0, false, "ideal"));
  const auto* eta = out.find("eta.F");
  ASSERT_NE(eta, nullptr);
  ASSERT_EQ(out.samples(), 3001u);  // 60 s at 50 Hz, both ends
  const std::size_t i30 = 1500;     // t = 30 s
  EXPECT_CLOSE((*eta)[i30], 0.245, 1e-10, 0.0);
  // The focus is the maximum of the linear record at the focus point.
  for (double v : *eta) EXPECT_LE(v, 0.245 + 1e-12);
}

TEST(WaveRun, PhaseShift180NegatesTheLinearFieldExactly) {
  const auto crest = bs::run_wave_only(focus_gauge_case(0.0, false, "flap"));
  const auto trough = bs::run_wave_only(focus_gauge_case(180.0, false, "flap"));
  ASSERT_EQ(crest.names(), trough.names());
  for (std::size_t c = 0; c < crest.channels.size(); ++c) {
    SCOPED_TRACE(crest.channels[c].name);
    double worst = 0.0;
    for (std::size_t i = 0; i < crest.samples(); ++i) {
      worst =
          std::max(worst, std::abs(crest.channels[c].samples[i] + trough.channels[c].samples[i]));
    }
    // cos(x + pi) = -cos(x) in floating point up to the rounding of the phase sum.
    EXPECT_LT(worst, 1e-12);
  }
}

TEST(WaveRun, ChannelsFollowTheGenerationMode) {
  const auto ideal = bs::run_wave_only(focus_gauge_case(0.0, true, "ideal"));
  EXPECT_EQ(ideal.names(), (std::vector<std::string>{"eta.F", "eta.U"}));
  const auto flap = bs::run_wave_only(focus_gauge_case(0.0, true, "flap"));
  EXPECT_EQ(flap.names(), (std::vector<std::string>{"eta.F", "eta.U", "paddle.stroke"}));
  EXPECT_DOUBLE_EQ(flap.dt, 0.02);
  EXPECT_FALSE(flap.engine_version.empty());
  // A stroke is needed to make the waves: the paddle moves.
  double stroke = 0.0;
  for (double v : *flap.find("paddle.stroke")) stroke = std::max(stroke, std::abs(v));
  EXPECT_GT(stroke, 0.01);
}

TEST(WaveRun, StillWaterIsFlat) {
  auto parsed = bc::Catalog::builtin().parse(
      R"({"name": "calm", "wave": {"type": "still"}, "duration": 5, "gauges": ["WG9"]})");
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  const auto out = bs::run_wave_only(*parsed.value);
  ASSERT_EQ(out.names(), std::vector<std::string>{"eta.WG9"});
  for (double v : out.channels[0].samples) EXPECT_EQ(v, 0.0);
}

TEST(WaveRun, ReportsIncreasingProgressAndHonoursCancellation) {
  const bc::CaseSpec spec = focus_gauge_case(0.0, true, "flap");
  std::vector<double> fractions;
  bs::RunControl control;
  control.progress = [&](double f) { fractions.push_back(f); };
  bs::run_wave_only(spec, control);
  ASSERT_FALSE(fractions.empty());
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  for (std::size_t i = 1; i < fractions.size(); ++i) EXPECT_GT(fractions[i], fractions[i - 1]);

  int polls = 0;
  control.cancelled = [&] { return ++polls > 2; };
  EXPECT_THROW(bs::run_wave_only(spec, control), bs::RunCancelled);
}
