// The longer synthetic recovery (label soak, skipped by default): five parameters of the test
// spar (plate drag and added mass, heave and pitch linear damping, the centre of gravity's
// height) from 40 s decays at 20 Hz with noise, records and decay features together. Source:
// the engine itself; tolerance 1 % (the bound) and 3-sigma coverage.
#include <gtest/gtest.h>

#include <cstdio>

#include "server/calibration/calibrate.hpp"
#include "server/calibration/test_floaters.hpp"
#include "tests/testing/closeness.hpp"

namespace cal = basintwin::calibration;
namespace ct = basintwin::calibration::testing;
using nlohmann::json;

namespace {

constexpr double kRecoveryTolerance = 0.01;
constexpr double kCoverageSigmas = 3.0;

TEST(CalibrationSoak, RecoversFiveParametersFromRecordsAndFeatures) {
  json truth = ct::spar(5.0, 50.0, 13.0, -0.72);
  truth["heave_plates"][0]["axial_ca"] = 0.85;
  const double truth_values[] = {5.0, 0.85, 50.0, 13.0, -0.72};
  auto record = [&](const std::string& name, const json& offset, const std::string& channel,
                    double noise, int seed) {
    return json{{"name", name},
                {"type", "record"},
                {"case", ct::decay_case(name, offset, 40.0, 20.0)},
                {"channels", {channel}},
                {"uncertainty", noise},
                {"measured", {{"simulate", truth}, {"noise", {{"std", noise}, {"seed", seed}}}}}};
  };
  json spec{{"name", "soak recovery"},
            {"floater", ct::spar()},
            {"parameters",
             {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 0.5}, {"upper", 20.0}},
              {{"path", "heave_plates[plate].axial_ca"}, {"lower", 0.3}, {"upper", 2.0}},
              {{"path", "damping.linear[2]"}, {"lower", 0.0}, {"upper", 500.0}, {"scale", 40.0}},
              {{"path", "damping.linear[4]"}, {"lower", 0.0}, {"upper", 100.0}, {"scale", 10.0}},
              {{"path", "mass.cog[2]"}, {"lower", -0.78}, {"upper", -0.6}, {"scale", 0.1}}}},
            {"targets",
             {record("heave-80", {{"heave", 0.08}}, "heave", 1e-4, 21),
              record("heave-30", {{"heave", 0.03}}, "heave", 1e-4, 22),
              record("pitch-5", {{"pitch_deg", 5.0}}, "pitch", 0.02, 23),
              {{"name", "heave period"},
               {"type", "natural_period"},
               {"case", ct::decay_case("heave-80", {{"heave", 0.08}}, 40.0, 20.0)},
               {"channel", "heave"},
               {"uncertainty", 0.01},
               {"measured", {{"simulate", truth}}}},
              {{"name", "pitch damping"},
               {"type", "damping_ratio"},
               {"case", ct::decay_case("pitch-5", {{"pitch_deg", 5.0}}, 40.0, 20.0)},
               {"channel", "pitch"},
               {"uncertainty", 0.002},
               {"measured", {{"simulate", truth}}}}}}};
  const auto parsed = cal::parse_calibration_spec(spec);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  EXPECT_EQ(parsed.value->cases.size(), 3u) << "feature targets share their records' cases";
  const auto r = cal::calibrate(*parsed.value);
  std::printf("%s: %s after %d iterations, cost %.4g -> %.4g, %zu runs on %d threads, %.1f s\n",
              r.name.c_str(), r.termination.c_str(), r.iterations, r.initial_cost, r.final_cost,
              r.engine_runs, r.threads, r.wall_seconds);
  EXPECT_EQ(r.termination, "CONVERGENCE") << r.message;
  ASSERT_EQ(r.parameters.size(), 5u);
  for (std::size_t j = 0; j < 5; ++j) {
    const auto& p = r.parameters[j];
    std::printf("  %-32s %10.6g -> %10.6g +- %.3g\n", p.path.c_str(), p.initial, p.final,
                p.std_dev.value_or(-1.0));
    EXPECT_CLOSE(p.final, truth_values[j], kRecoveryTolerance, 0.0) << p.path;
    ASSERT_TRUE(p.std_dev.has_value()) << p.path;
    EXPECT_LT(std::abs(p.final - truth_values[j]), kCoverageSigmas * *p.std_dev) << p.path;
  }
}

}  // namespace
