// The calibration fit on synthetic measurements (the source of truth is the engine itself):
//  - recovery: four parameters of the test spar (plate drag, heave and pitch linear damping,
//    the centre of gravity's height) perturbed by 20-30 %; its heave decays from 80 and 30 mm
//    (two amplitudes separate the linear from the quadratic damping) and a pitch decay,
//    simulated with the perturbed values plus seeded Gaussian noise, are the measurement; the
//    fit starts from the unperturbed values and must land within 1 % of the truth, with
//    standard deviations that cover it (|fit - truth| < 3 sigma);
//  - identifiability: two identical coaxial plates at the same place act only through the sum
//    of their drag coefficients: both are reported as not identifiable, the third parameter
//    is identified;
//  - a trial step whose run fails is rejected (the fit goes on); initial parameters whose run
//    diverges are an error naming the run, not a crash.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/run.hpp"

#include "server/calibration/calibrate.hpp"
#include "server/calibration/test_floaters.hpp"
#include "tests/testing/closeness.hpp"

namespace cal = basintwin::calibration;
namespace ct = basintwin::calibration::testing;
using nlohmann::json;

namespace {

// The 1 % the issue asks for; the noise below keeps the fit's own scatter (its std_dev) well
// inside it, so the bound tests the solver and the residual model, not luck.
constexpr double kRecoveryTolerance = 0.01;
// Coverage: a 3-sigma interval holds the truth with 99.7 % probability for a linear model.
constexpr double kCoverageSigmas = 3.0;

void expect_recovery(const cal::CalibrationResult& r) {
  const ct::RecoveryTruth t;
  const double truth[] = {t.plate_cd, t.b_heave, t.b_pitch, t.cog_z};
  ASSERT_EQ(r.parameters.size(), 4u);
  EXPECT_EQ(r.termination, "CONVERGENCE") << r.message;
  EXPECT_TRUE(r.not_identifiable.empty());
  // At the optimum the residuals are the added noise: 2 F / (m - n) is a chi-square per degree
  // of freedom, 1 within 3 x sqrt(2 / (m - n)) (0.17 here).
  EXPECT_GT(r.residual_variance, 0.8);
  EXPECT_LT(r.residual_variance, 1.2);
  for (std::size_t j = 0; j < 4; ++j) {
    const auto& p = r.parameters[j];
    SCOPED_TRACE(p.path);
    EXPECT_CLOSE(p.final, truth[j], kRecoveryTolerance, 0.0);
    ASSERT_TRUE(p.std_dev.has_value());
    EXPECT_GT(*p.std_dev, 0.0);
    EXPECT_LT(std::abs(p.final - truth[j]), kCoverageSigmas * *p.std_dev)
        << "fit " << p.final << " truth " << truth[j] << " std_dev " << *p.std_dev;
    // The scatter is well inside the 1 %: the recovery bound is not met by chance.
    EXPECT_LT(*p.std_dev, kRecoveryTolerance / kCoverageSigmas * std::abs(truth[j]));
  }
  ASSERT_EQ(r.targets.size(), 3u);
  for (const auto& tr : r.targets) EXPECT_LT(tr.cost_after, tr.cost_before) << tr.name;
  EXPECT_FALSE(r.history.empty());
  EXPECT_EQ(r.calibrated_document["id"], "test-spar-cal");
}

void print(const cal::CalibrationResult& r) {
  std::printf("%s: %s after %d iterations, cost %.4g -> %.4g, %zu runs on %d threads, %.2f s\n",
              r.name.c_str(), r.termination.c_str(), r.iterations, r.initial_cost, r.final_cost,
              r.engine_runs, r.threads, r.wall_seconds);
  for (const auto& p : r.parameters) {
    std::printf("  %-32s %10.6g -> %10.6g +- %.3g\n", p.path.c_str(), p.initial, p.final,
                p.std_dev.value_or(-1.0));
  }
}

TEST(CalibrationFit, RecoversFourPerturbedParametersOfTheSpar) {
  // 20 s decays at 10 Hz; noise 0.1 mm in heave (a basin tracker's figure), 0.02 deg in pitch.
  const auto parsed = cal::parse_calibration_spec(ct::recovery_spec(20.0, 10.0, 1e-4, 0.02));
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  const auto r = cal::calibrate(*parsed.value);
  print(r);
  expect_recovery(r);
}

TEST(CalibrationFit, CoaxialTwinPlatesAreNotIdentifiableSeparately) {
  const json truth = ct::spar(3.0, 50.0, 10.0, -0.7, true);
  json spec{{"name", "twin plates"},
            {"floater", ct::spar(2.0, 40.0, 10.0, -0.7, true)},
            {"parameters",
             {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 0.1}, {"upper", 10.0}},
              {{"path", "heave_plates[plate copy].axial_cd"}, {"lower", 0.1}, {"upper", 10.0}},
              {{"path", "damping.linear[2]"}, {"lower", 0.0}, {"upper", 500.0}}}},
            {"targets",
             {{{"name", "heave decay"},
               {"type", "record"},
               {"case", ct::decay_case("heave-decay", {{"heave", 0.08}}, 15.0, 10.0)},
               {"channels", {"heave"}},
               {"measured", {{"simulate", truth}}}}}}};
  const auto parsed = cal::parse_calibration_spec(spec);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  const auto r = cal::calibrate(*parsed.value);
  print(r);
  EXPECT_EQ(r.not_identifiable, (std::vector<std::string>{"heave_plates[plate].axial_cd",
                                                          "heave_plates[plate copy].axial_cd"}));
  EXPECT_EQ(r.rank, 2);
  ASSERT_EQ(r.parameters.size(), 3u);
  EXPECT_FALSE(r.parameters[0].std_dev.has_value());
  EXPECT_FALSE(r.parameters[1].identifiable);
  EXPECT_TRUE(r.parameters[2].identifiable);
  ASSERT_TRUE(r.parameters[2].std_dev.has_value());
  // What the targets do identify comes out right: the sum of the two drag coefficients and
  // the linear damping (noise-free measurement: 1e-3 leaves room for the stop rule).
  EXPECT_CLOSE(r.parameters[0].final + r.parameters[1].final, 6.0, 1e-3, 0.0);
  EXPECT_CLOSE(r.parameters[2].final, 50.0, 1e-3, 0.0);
  bool warned = false;
  for (const auto& w : r.warnings) {
    warned = warned || (w.find("cannot identify heave_plates[plate].axial_cd, "
                               "heave_plates[plate copy].axial_cd") != std::string::npos);
  }
  EXPECT_TRUE(warned);
}

TEST(CalibrationFit, ATrialStepWhoseRunFailsIsRejectedNotACrash) {
  // A heave damping ratio of 0.9 is out of reach of the decay analysis (a decay that damped
  // has fewer than three peaks above 2 % of the first): the first Gauss-Newton-like step
  // toward it lands there, its evaluation fails, and the solver shrinks its step instead.
  json spec{{"name", "overdamped"},
            {"floater", ct::spar()},
            {"parameters", {{{"path", "damping.linear[2]"}, {"lower", 0.0}, {"upper", 3000.0}}}},
            {"solver", {{"max_iterations", 8}}},
            {"targets",
             {{{"name", "heave damping"},
               {"type", "damping_ratio"},
               {"case", ct::decay_case("heave-decay", {{"heave", 0.05}}, 20.0, 10.0)},
               {"channel", "heave"},
               {"value", 0.9},
               {"uncertainty", 0.01}}}}};
  const auto parsed = cal::parse_calibration_spec(spec);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  const auto r = cal::calibrate(*parsed.value);
  print(r);
  EXPECT_GT(r.failed_evaluations, 0u);
  EXPECT_NE(r.last_failure.find("decay analysis"), std::string::npos) << r.last_failure;
  EXPECT_LT(r.final_cost, r.initial_cost);  // it still moved toward the target
  bool rejected_row = false;
  for (const auto& h : r.history) rejected_row = rejected_row || !h.step_accepted;
  EXPECT_TRUE(rejected_row);
}

TEST(CalibrationFit, InitialParametersThatCapsizeAreAnErrorNamingTheRun) {
  // The centre of gravity far above the metacentre: the spar capsizes, the run stops.
  json spec{{"name", "capsize"},
            {"floater", ct::spar(4.0, 40.0, 10.0, 1.5)},
            {"parameters", {{{"path", "damping.linear[4]"}, {"lower", 0.0}, {"upper", 100.0}}}},
            {"targets",
             {{{"name", "pitch period"},
               {"type", "natural_period"},
               {"case", ct::decay_case("pitch-decay", {{"pitch_deg", 5.0}}, 20.0, 10.0)},
               {"channel", "pitch"},
               {"value", 3.0}}}}};
  const auto parsed = cal::parse_calibration_spec(spec);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  try {
    cal::calibrate(*parsed.value);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("the initial parameters do not give a usable run"), std::string::npos) << m;
    EXPECT_NE(m.find("pitch-decay"), std::string::npos) << m;
  }
}

// Pair recovery (source: the engine itself): three parameters of the spar perturbed by 20 to
// 30 % (plate drag 4 -> 5, pitch linear damping 10 -> 13 N m s/rad, centre of gravity z -0.70
// -> -0.72 m); the measurement is the crest/trough pair of a focused group (F11's spectrum
// and focus amplitude) run with the perturbed spar, seeded Gaussian noise on both records;
// the target compares the heave and pitch odd and even parts. With independent white noise
// of std s on the two records, odd = (crest - trough) / 2 and even = (crest + trough) / 2
// carry independent white noise of std s / sqrt(2): the residuals are independent, so the
// covariance's standard deviations are the right yardstick for the 3-sigma coverage.
TEST(CalibrationFit, RecoversThreeParametersFromACrestTroughPair) {
  const double noise_heave = 4e-5, noise_pitch = 0.005;  // m, deg: an optical tracker's precision
  const json truth = ct::spar(5.0, 40.0, 13.0, -0.72);
  // One target per channel, each with its channel's noise (a measured pair has one noise std).
  auto pair_target = [&](const char* channel, double noise, int seed) {
    return json{{"name", std::string("focused pair, ") + channel},
                {"type", "pair"},
                {"case", ct::focused_case("group", 30.0, 10.0)},
                {"channels", {channel}},
                {"parts", {"odd", "even"}},
                {"window", {5.0, 30.0}},
                {"uncertainty", noise / std::sqrt(2.0)},
                {"measured", {{"simulate", truth}, {"noise", {{"std", noise}, {"seed", seed}}}}}};
  };
  json spec{
      {"name", "pair recovery"},
      {"floater", ct::spar()},
      {"parameters",
       {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 0.5}, {"upper", 20.0}},
        {{"path", "damping.linear[4]"}, {"lower", 0.0}, {"upper", 100.0}, {"scale", 10.0}},
        {{"path", "mass.cog[2]"}, {"lower", -0.78}, {"upper", -0.6}, {"scale", 0.1}}}},
      {"targets", {pair_target("heave", noise_heave, 21), pair_target("pitch", noise_pitch, 22)}}};
  const auto parsed = cal::parse_calibration_spec(spec);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  // The two targets share the crest and trough runs: 2 cases.
  EXPECT_EQ(parsed.value->cases.size(), 2u);
  const auto r = cal::calibrate(*parsed.value);
  print(r);
  const double expected[] = {5.0, 13.0, -0.72};
  EXPECT_EQ(r.termination, "CONVERGENCE") << r.message;
  EXPECT_TRUE(r.not_identifiable.empty());
  // The residuals left are the noise: 2 F / (m - n) near 1 (3 x sqrt(2 / (m - n)) = 0.12).
  EXPECT_GT(r.residual_variance, 0.85);
  EXPECT_LT(r.residual_variance, 1.15);
  ASSERT_EQ(r.parameters.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    const auto& p = r.parameters[j];
    SCOPED_TRACE(p.path);
    EXPECT_CLOSE(p.final, expected[j], kRecoveryTolerance, 0.0);
    ASSERT_TRUE(p.std_dev.has_value());
    EXPECT_LT(std::abs(p.final - expected[j]), kCoverageSigmas * *p.std_dev)
        << "fit " << p.final << " truth " << expected[j] << " std_dev " << *p.std_dev;
    EXPECT_LT(*p.std_dev, kRecoveryTolerance / kCoverageSigmas * std::abs(expected[j]));
  }
}

// The peak ratios are the decomposition summary's (analysis::summarize, which the server's
// summary and the paper comparison use): computed independently here from the same two runs
// decomposed by analysis::decompose_pair, they agree to round-off.
TEST(CalibrationFit, PeakAndChannelRatiosAreTheSummarysRatios) {
  namespace ba = basintwin::analysis;
  const json truth = ct::spar(5.0, 40.0, 13.0, -0.72);
  json spec{
      {"name", "ratios"},
      {"floater", ct::spar()},
      {"parameters", {{{"path", "heave_plates[plate].axial_cd"}, {"lower", 0.5}, {"upper", 20.0}}}},
      {"targets",
       {{{"name", "heave sub/odd"},
         {"type", "peak_ratio"},
         {"case", ct::focused_case("group", 30.0, 10.0)},
         {"channel", "heave"},
         {"part", "even_sub"},
         {"measured", {{"simulate", truth}}}},
        {{"name", "pitch/heave odd"},
         {"type", "channel_ratio"},
         {"case", ct::focused_case("group", 30.0, 10.0)},
         {"channel", "pitch"},
         {"reference_channel", "heave"},
         {"measured", {{"simulate", truth}}}}}}};
  const auto parsed = cal::parse_calibration_spec(spec);
  ASSERT_TRUE(parsed.ok()) << parsed.message();
  const auto& s = *parsed.value;
  ASSERT_EQ(s.cases.size(), 2u);
  // The independent route: run both twins, decompose, summarise.
  auto figures = [&](const json& floater) {
    auto run = [&](const basintwin::cases::CaseSpec& c) {
      basintwin::cases::CaseSpec k = c;
      const auto f = basintwin::floaters::parse_floater(floater, "floater");
      k.floater = "floater";
      k.floater_definition = basintwin::floaters::to_json(*f.value).dump();
      return cal::table_of(basintwin::sim::run_case(k));
    };
    const auto crest = run(s.cases[0]), trough = run(s.cases[1]);
    const auto d = ba::decompose_pair({"crest", &crest}, {"trough", &trough});
    double heave_ratio = NAN, heave_odd = NAN, pitch_odd = NAN;
    for (const auto& c : ba::summarize(d)) {
      for (const auto& p : c.parts) {
        if (c.channel == "heave" && p.part == "even_sub") heave_ratio = p.peak.ratio_to_odd;
        if (c.channel == "heave" && p.part == "odd") heave_odd = p.peak.peak;
        if (c.channel == "pitch" && p.part == "odd") pitch_odd = p.peak.peak;
      }
    }
    return std::make_pair(heave_ratio, pitch_odd / heave_odd);
  };
  const auto [truth_sub, truth_pitch] = figures(truth);
  ASSERT_TRUE(std::isfinite(truth_sub) && truth_sub > 0.0);
  // Round-off only: the same operations on the same numbers. The measured values (the spec
  // reader's route) ...
  EXPECT_CLOSE(s.targets[0].measured_value, truth_sub, 1e-12, 0.0);
  EXPECT_CLOSE(s.targets[1].measured_value, truth_pitch, 1e-12, 0.0);
  // ... and the simulated ones at the start of a fit (the evaluator's route), the base spar.
  auto one_step = s;
  one_step.solver.max_iterations = 1;
  const auto r = cal::calibrate(one_step);
  const auto [base_sub, base_pitch] = figures(ct::spar());
  ASSERT_TRUE(r.targets[0].before && r.targets[1].before);
  EXPECT_CLOSE(*r.targets[0].before, base_sub, 1e-12, 0.0);
  EXPECT_CLOSE(*r.targets[1].before, base_pitch, 1e-12, 0.0);
  EXPECT_NE(base_sub, truth_sub);  // the plate drag moves the ratio: the check is not vacuous
}

}  // namespace
