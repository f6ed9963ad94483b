// Mooring lines that go slack and snap taut (issue 18), run through the case schema as a
// user would:
//  - the issue's four-line 2 mm Dyneema mooring (tests/mooring/data/dyneema-four-line.json,
//    the reproduction case of the issue; MoorDyn 2.7.1 runs it with explicit RK2 at 2e-5 s)
//    in `mooring_only` mode at 5 ms line steps, internal damping ratio 0, 0.5, 0.8 and 1.5:
//    every run completes through the front lines' slack-taut cycles, and where the lines are
//    taut the fairlead tensions at 0.8 and 0 agree (source: the rope behind its spring is
//    quasi-static at the drive's 2 s and 12 s periods, so the damping force, about
//    BA (dT/dt) / EA = 3e-3 N, is all it can change);
//  - m2F11 from the catalogue with its amplitude raised by 40 % (Miche's limit allows 60 %)
//    in the coupled (`free`) run of the paper floater, its lines lengthened so that a back
//    line goes slack in the group (the built-in's 67-89 N of pretension keep its lines above
//    58 N even at 1.5 times the amplitude): the run completes, no tension is negative, and
//    the lines' energy bookkeeping balances: replaying the run's motion through the same
//    mooring, the work the fairleads do on the lines minus the change of the lines'
//    mechanical energy (the dissipation) never falls below zero (source: the lines are
//    passive: drag, internal damping and the scheme's numerical damping only take energy).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "engine/cases/case_parser.hpp"
#include "engine/cases/catalog.hpp"
#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"
#include "engine/sim/floater_run.hpp"
#include "engine/sim/prescribed_motion.hpp"
#include "engine/sim/run.hpp"

namespace bc = basintwin::cases;
namespace bs = basintwin::sim;
namespace bm = basintwin::mooring;
namespace bf = basintwin::floaters;
using nlohmann::json;

namespace {

std::string data_dir() {
  const char* src = std::getenv("BASINTWIN_SOURCE_DIR");
  return std::string(src != nullptr ? src : ".") + "/tests/mooring/data";
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The issue's case at damping ratio zeta.
bc::CaseSpec issue_case(double zeta) {
  json doc = json::parse(read_text(data_dir() + "/dyneema-four-line.json"));
  doc["floater"]["mooring"]["defaults"]["internal_damping_ratio"] = zeta;
  const auto parsed = bc::Catalog::builtin().parse(doc.dump(), bc::files_relative_to(data_dir()));
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

std::vector<double> channel(const bs::RunOutput& out, const std::string& name) {
  const auto* c = out.find(name);
  EXPECT_NE(c, nullptr) << name;
  return c != nullptr ? *c : std::vector<double>{};
}

// A line counts as slack below this fairlead tension [N] (the spring then carries only the
// rope's sag, about 0.1 N of wet weight).
constexpr double kSlack = 1.0;

TEST(IssueCase, CompletesThroughSlackAndSnapAtEveryDampingRatio) {
  std::vector<double> taut_ml1_zeta0, taut_ml3_zeta0;
  for (const double zeta : {0.0, 0.5, 0.8, 1.5}) {
    bs::RunOutput out;
    ASSERT_NO_THROW(out = bs::run_case(issue_case(zeta), {})) << "zeta " << zeta;
    const auto ml1 = channel(out, "tension.ML1"), ml3 = channel(out, "tension.ML3");
    ASSERT_EQ(ml1.size(), 12001u);  // 60 s at 200 Hz
    const auto [lo, hi] = std::minmax_element(ml1.begin(), ml1.end());
    // The case is the hard one: the front lines go slack and snap back to tens of N.
    EXPECT_LT(*lo, 1e-2) << "zeta " << zeta;
    EXPECT_GT(*hi, 30.0) << "zeta " << zeta;
    for (const auto* c : {&ml1, &ml3}) {
      for (const double t : *c) ASSERT_TRUE(std::isfinite(t) && t >= 0.0) << "zeta " << zeta;
    }
    const std::size_t slack =
        std::count_if(ml1.begin(), ml1.end(), [](double t) { return t < kSlack; });
    std::cout << "measured: zeta " << zeta << ": ML1 " << *lo << " .. " << *hi << " N, slack in "
              << slack << " of " << ml1.size() << " samples\n";
    if (zeta == 0.0) {
      taut_ml1_zeta0 = ml1;
      taut_ml3_zeta0 = ml3;
    }
    if (zeta != 0.8) continue;
    // Where both runs are taut, damping 0.8 and 0 agree. The damping force in a taut rope is
    // about BA (dT/dt) / EA = 14.8 N s x 60 N/s / 3.1e5 N = 3e-3 N, 8e-5 of the 37 N range
    // (measured: ML1 within 5.2e-4 N, ML3 within 9e-6 N). 2e-4 of the range keeps a margin
    // while a damping law that leaked into the quasi-static response (damping the spring,
    // or the body's velocity) would differ by newtons.
    constexpr double kTautAgreementOfRange = 2e-4;
    const double range = *hi - *lo;
    for (const auto& [name, a, b] :
         {std::tuple{"ML1", &ml1, &taut_ml1_zeta0}, std::tuple{"ML3", &ml3, &taut_ml3_zeta0}}) {
      double worst = 0.0;
      std::size_t compared = 0;
      for (std::size_t k = 0; k < a->size(); ++k) {
        if ((*a)[k] < kSlack || (*b)[k] < kSlack) continue;
        worst = std::max(worst, std::abs((*a)[k] - (*b)[k]));
        ++compared;
      }
      std::cout << "measured: " << name << " taut, zeta 0.8 vs 0: worst " << worst << " N over "
                << compared << " samples\n";
      EXPECT_GT(compared, 8000u) << name;
      EXPECT_LT(worst, kTautAgreementOfRange * range) << name;
    }
  }
}

// m2F11 (Aliyar et al. 2024, Table 2) at 1.4 times its amplitude, 40 s (the group focuses at
// 30 s), with tetrasub-1to40's front lines lengthened from 4.5 to 5.2 m and its back lines
// from 3.5 to 3.7 m: the pretensions drop to about 20 N and the back lines go slack in the
// group's troughs.
bc::CaseSpec slackening_m2f11() {
  const bc::CaseSpec* base = bc::Catalog::builtin().find_case("m2F11");
  EXPECT_NE(base, nullptr);
  json doc = bc::to_json(*base);
  doc["name"] = "m2F11-slack";
  doc["duration"] = 40.0;
  doc["gauges"] = json::array();
  doc["wave"]["focus_amplitude"] = 1.4 * base->wave.focus_amplitude;
  doc["wave"]["hs"] = 1.4 * base->wave.hs;
  json floater = bf::to_json(*bf::find_builtin_floater("tetrasub-1to40"));
  floater["id"] = "tetrasub-1to40-long-lines";
  for (auto& line : floater["mooring"]["lines"]) {
    const bool front = line["name"] == "ML1" || line["name"] == "ML2";
    line["length"] = front ? 5.2 : 3.7;
  }
  doc["floater"] = floater;
  const auto parsed = bc::Catalog::builtin().parse(doc.dump());
  EXPECT_TRUE(parsed.ok()) << parsed.message();
  return *parsed.value;
}

TEST(CoupledRun, M2F11WithASlackeningLineCompletesAndItsLinesArePassive) {
  const bc::CaseSpec spec = slackening_m2f11();
  const auto floater = bs::case_floater(spec);
  ASSERT_TRUE(floater.has_value());
  bs::FloaterRunInfo info;
  bs::RunOutput out;
  ASSERT_NO_THROW(out = bs::run_floater(spec, *floater, {}, {}, &info));
  const std::vector<std::string> names = {"ML1", "ML2", "ML3", "ML4"};
  double slack_min = 1e300;
  for (const auto& n : names) {
    const auto t = channel(out, "tension." + n);
    for (const double x : t) ASSERT_TRUE(std::isfinite(x) && x >= 0.0) << n;
    slack_min = std::min(slack_min, *std::min_element(t.begin(), t.end()));
  }
  std::cout << "measured: pretensions " << info.pretensions[0] << ", " << info.pretensions[2]
            << " N; smallest fairlead tension " << slack_min << " N\n";
  EXPECT_LT(slack_min, 1e-2) << "a line must go slack, or the test tests nothing";

  // Energy bookkeeping: the run's motion (surge .. yaw about the equilibrium, 200 Hz)
  // through a natural cubic spline drives the same lines at the run's 5 ms step. Work in:
  // W = sum over fairleads of the integral of -F_body . v_fairlead (trapezoidal), stored:
  // the lines' mechanical energy E (kinetic with added mass, elastic, springs, weight in
  // water, bed). The dissipation W - (E - E0) may not go negative beyond the quadrature
  // error of W, of order (omega dt)^2 / 12 of the energy exchanged, here below 1e-4 J for
  // 0.1 J exchanged (measured: see the output).
  bc::MotionSpec motion;
  motion.type = bc::MotionType::kTable;
  motion.time = std::vector<double>(out.samples());
  for (std::size_t k = 0; k < out.samples(); ++k) motion.time[k] = out.start_time + k * out.dt;
  const char* dofs[6] = {"surge", "sway", "heave", "roll", "pitch", "yaw"};
  for (int d = 0; d < 6; ++d) motion.values[d] = channel(out, dofs[d]);
  const bs::PrescribedMotion replay(motion);
  bm::Mooring lines = bs::make_mooring(*floater, spec.basin);
  const Eigen::Vector3d ref = floater->body.reference_point;
  auto pose_at = [&](double t) {
    const bs::BodyMotion m = replay.body_at(t, info.equilibrium, ref);
    return std::pair{bm::BodyPose{m.pose.position, m.pose.rotation()},
                     bm::BodyVelocity{m.twist.linear, m.twist.angular}};
  };
  auto [pose, vel] = pose_at(0.0);
  ASSERT_TRUE(lines.solve_static(pose).converged);
  auto energy = [&](const bm::BodyPose& p) {
    double e = 0.0;
    for (std::size_t i = 0; i < lines.size(); ++i)
      e += lines.line(i).mechanical_energy(lines.fairlead_inputs(i, p).fairlead_position);
    return e;
  };
  auto power_in = [&](const bm::BodyPose& p, const bm::BodyVelocity& v) {
    double w = 0.0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const bm::LineInputs in = lines.fairlead_inputs(i, p, v);
      w -= lines.line(i).outputs(in).fairlead_force.dot(in.fairlead_velocity);
    }
    return w;
  };
  const double e0 = energy(pose);
  constexpr double kDt = 0.005;
  const int steps = static_cast<int>(std::lround(spec.duration / kDt));
  double work = 0.0, p_prev = power_in(pose, vel), worst = 0.0, exchanged = 0.0;
  for (int k = 1; k <= steps; ++k) {
    std::tie(pose, vel) = pose_at(k * kDt);
    ASSERT_NO_THROW(lines.step(pose, vel, kDt)) << "replay at t = " << k * kDt;
    const double p_now = power_in(pose, vel);
    work += 0.5 * (p_prev + p_now) * kDt;
    exchanged = std::max(exchanged, std::abs(work));
    p_prev = p_now;
    worst = std::min(worst, work - (energy(pose) - e0));
  }
  const double dissipated = work - (energy(pose) - e0);
  std::cout << "measured: work by the fairleads " << work << " J, dissipated " << dissipated
            << " J, most negative running dissipation " << worst << " J, largest |work| "
            << exchanged << " J\n";
  constexpr double kQuadratureOfExchanged = 1e-3;
  EXPECT_GE(worst, -kQuadratureOfExchanged * exchanged);
  EXPECT_GE(dissipated, 0.0);
}

}  // namespace
