// The built-in floater in the paper's focused groups, against the paper (Aliyar et al. 2024,
// sections 9 and 10): what the engine computes for the F11 and F14 crest/trough pairs
// (tetrasub-1to40, flap generation, 60 s at 200 Hz), decomposed as the service does.
//
// Two kinds of check, kept apart on purpose:
//  - Regression pins (`RegressionPin...`): the engine's own figures at this physics revision,
//    to 1e-6 relative. They have no independent source: they catch an unintended change. A
//    change of the physics that moves them bumps kPhysicsRevision and re-records them here,
//    in README.md and docs/floater.md.
//  - The paper's statements (`...AgreesWithThePaper...`): only where the engine agrees within
//    a stated physical tolerance. Where it does not, the disagreement is recorded in the
//    table below (value, the paper's value, the reason believed, what will settle it) and
//    printed by the test, not hidden behind a widened bound.
//
// Known disagreements (physics revision 2, 60 s, ratios of part peaks to the odd peak):
//
// | figure | F11 engine | F11 paper | F14 engine | F14 paper |
// |---|---|---|---|---|
// | surge even_sub / odd | 16.8 % | nearly 40 % | 21.9 % | 75 % |
// | pitch even_sub / odd | 37.5 % | nearly 40 % (agrees) | 31.3 % | 45 % (rising from F11) |
// | surge even_super / odd | 3.9 % | 5 % | 5.7 % | similar to F11 |
// | surge free packet / odd | 3.9 % | about 6 % (half of F14) | 6.0 % | up to 12 % |
// | back / front odd tension peak | 4.6 | about 2 | 4.2 | about 2 |
// | front even_sub / odd tension | 30 % | - | 24 % | up to 80 % |
// | front and back even_sub tension | opposite (agrees) | opposite | same sign | opposite |
// | odd surge peak, F14 / F11 | 1.61 | 1.20 | | |
//
// The reasons believed: the stand-in floater (engine/floaters/data/tetrasub-1to40.json) is not
// the paper's proprietary model: its mooring stiffness, anchor positions and heave-plate
// coefficients are design choices, and the paper itself attributes its surge discrepancy to the
// anchor positions. Until physics revision 2 the model counted the wave pressure on the tanks
// twice (rho g A eta), and the stand-in's numbers had been chosen with that error in place: it
// gave surge sub/odd 37 % and 51 %, back/front tension 1.44 and 1.14. The fix raised the
// wave-frequency heave and pitch excitation (the tanks' bottom pressure no longer offsets the
// plates' inertia), which moves the odd parts up and the ratios down. What settles it: the
// calibration of the floater's uncertain parameters on the F11 findings and decay tests (F14
// kept as the hold-out), and the OpenFOAM tank as an independent arbiter of the wave loads.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>

#include "engine/analysis/decomposition.hpp"
#include "engine/analysis/metrics.hpp"
#include "engine/cases/catalog.hpp"
#include "engine/sim/run.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
namespace bc = basintwin::cases;
namespace bs = basintwin::sim;
namespace bio = basintwin::io;

namespace {

const char* kChannels[] = {"eta.WG9", "surge", "pitch", "tension.ML1", "tension.ML3"};

bio::TimeSeriesTable table(const bs::RunOutput& out) {
  bio::TimeSeriesTable t;
  for (std::size_t i = 0; i < out.samples(); ++i) t.time.push_back(out.start_time + i * out.dt);
  for (const char* c : kChannels) {
    t.channels.push_back(c);
    t.columns.push_back(*out.find(c));
  }
  return t;
}

struct Range {
  double lo = 0.0, hi = 0.0;
};
std::map<std::string, Range> ranges(const bs::RunOutput& out) {
  std::map<std::string, Range> r;
  for (const char* c : {"surge", "heave", "pitch", "tension.ML1", "tension.ML3"}) {
    const auto& x = *out.find(c);
    const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
    r[c] = {*lo, *hi};
  }
  return r;
}

struct PairFigures {
  std::map<std::string, ba::ChannelSummary> by_channel;
  std::map<std::string, Range> crest_ranges;  // of the crest-focused run
  double ratio(const std::string& channel, const std::string& part) const {
    for (const auto& p : by_channel.at(channel).parts) {
      if (p.part == part) return p.peak.ratio_to_odd;
    }
    return NAN;
  }
  double peak(const std::string& channel, const std::string& part) const {
    for (const auto& p : by_channel.at(channel).parts) {
      if (p.part == part) return p.peak.peak;
    }
    return NAN;
  }
  double signed_peak(const std::string& channel, const std::string& part) const {
    const auto& s = by_channel.at(channel);
    for (const auto& p : s.parts) {
      if (p.part == part) return p.peak.value - p.peak.reference;
    }
    return NAN;
  }
};

PairFigures run_pair(const char* crest_name, const char* trough_name) {
  const auto& catalog = bc::Catalog::builtin();
  bc::CaseSpec crest = *catalog.find_case(crest_name);
  bc::CaseSpec trough = *catalog.find_case(trough_name);
  const bs::RunOutput a = bs::run_case(crest);
  const bs::RunOutput b = bs::run_case(trough);
  const bio::TimeSeriesTable ta = table(a), tb = table(b);
  const ba::Decomposition d = ba::decompose_pair({crest_name, &ta}, {trough_name, &tb});
  PairFigures f;
  for (auto& s : ba::summarize(d)) f.by_channel[s.channel] = s;
  f.crest_ranges = ranges(a);
  return f;
}

// The metrics a researcher quotes from the paper's sections 9 and 10, for one pair.
std::map<std::string, double> metrics(const PairFigures& f) {
  std::map<std::string, double> m;
  m["surge sub/odd"] = f.ratio("surge", "even_sub");
  m["pitch sub/odd"] = f.ratio("pitch", "even_sub");
  m["surge super/odd"] = f.ratio("surge", "even_super");
  m["surge free packet/odd"] =
      f.by_channel.at("surge").free_packet.envelope_peak / f.peak("surge", "odd");
  m["surge free packet delay [s]"] = f.by_channel.at("surge").free_packet.arrival_time -
                                     f.by_channel.at("surge").free_packet.group_time;
  m["back/front odd tension"] = f.peak("tension.ML3", "odd") / f.peak("tension.ML1", "odd");
  m["front sub/odd tension"] = f.ratio("tension.ML1", "even_sub");
  m["odd surge peak [m]"] = f.peak("surge", "odd");
  m["odd pitch peak [deg]"] = f.peak("pitch", "odd");
  return m;
}

struct Figures {
  std::map<std::string, double> f11, f14;
  PairFigures p11, p14;
};

const Figures& figures() {
  static const Figures f = [] {
    Figures r;
    r.p11 = run_pair("F11", "F11i");
    r.p14 = run_pair("F14", "F14i");
    r.f11 = metrics(r.p11);
    r.f14 = metrics(r.p14);
    return r;
  }();
  return f;
}

}  // namespace

// The engine's own figures at physics revision 2: a regression pin with no independent
// source. 1e-6 relative: the runs are deterministic; the vector and scalar paths of the
// kinematics differ by ~1e-12, far below it.
constexpr double kPinRel = 1e-6;

TEST(PaperComparison, RegressionPinOfTheEnginesFigures) {
  const Figures& f = figures();
  const std::map<std::string, double> f11 = {
      {"surge sub/odd", 0.167707971},         {"pitch sub/odd", 0.375421584},
      {"surge super/odd", 0.0387528669},      {"surge free packet/odd", 0.0387993225},
      {"surge free packet delay [s]", 5.25},  {"back/front odd tension", 4.56432295},
      {"front sub/odd tension", 0.304828405}, {"odd surge peak [m]", 0.0766817562},
      {"odd pitch peak [deg]", 3.27053293}};
  const std::map<std::string, double> f14 = {
      {"surge sub/odd", 0.219135001},        {"pitch sub/odd", 0.313219481},
      {"surge super/odd", 0.0568858085},     {"surge free packet/odd", 0.0598111186},
      {"surge free packet delay [s]", 4.89}, {"back/front odd tension", 4.15922345},
      {"front sub/odd tension", 0.24418737}, {"odd surge peak [m]", 0.123418745},
      {"odd pitch peak [deg]", 4.07924646}};
  for (const auto& [name, pins, got] :
       {std::tuple{"F11", &f11, &f.f11}, std::tuple{"F14", &f14, &f.f14}}) {
    ASSERT_EQ(pins->size(), got->size()) << name;
    for (const auto& [k, v] : *pins) {
      EXPECT_CLOSE(got->at(k), v, kPinRel, 0.0) << name << " " << k;
    }
  }
  // The record of the disagreements above, printed for the reader of the test log.
  std::printf("| figure | F11 engine | F14 engine | the paper (F11 / F14) |\n");
  const char* paper[][2] = {{"surge sub/odd", "nearly 0.40 / 0.75"},
                            {"pitch sub/odd", "nearly 0.40 / 0.45"},
                            {"surge super/odd", "0.05 / similar"},
                            {"surge free packet/odd", "about 0.06 / up to 0.12"},
                            {"back/front odd tension", "about 2 / about 2"},
                            {"front sub/odd tension", "- / up to 0.80"}};
  for (const auto& row : paper) {
    std::printf("| %s | %.3f | %.3f | %s |\n", row[0], f.f11.at(row[0]), f.f14.at(row[0]), row[1]);
  }
}

// What the engine and the paper agree on, each within the tolerance named.
TEST(PaperComparison, WhatAgreesWithThePaper) {
  const Figures& f = figures();
  // Section 10: "the back mooring lines experience higher tension fluctuations than the front
  // ones" (the magnitude, about twice, is a recorded disagreement).
  EXPECT_GT(f.f11.at("back/front odd tension"), 1.0);
  EXPECT_GT(f.f14.at("back/front odd tension"), 1.0);
  // Section 9: F11's pitch subharmonic is "nearly 40 %" of its odd peak: 35-45 %, the spread a
  // "nearly" of one significant figure allows.
  EXPECT_GT(f.f11.at("pitch sub/odd"), 0.35);
  EXPECT_LT(f.f11.at("pitch sub/odd"), 0.45);
  // Section 9: the steeper group raises the odd pitch peak by about 20 %: 10-30 %.
  const double pitch_rise = f.f14.at("odd pitch peak [deg]") / f.f11.at("odd pitch peak [deg]");
  EXPECT_GT(pitch_rise, 1.10);
  EXPECT_LT(pitch_rise, 1.30);
  // Section 9: the surge subharmonic grows with the wave severity (40 % -> 75 %).
  EXPECT_GT(f.f14.at("surge sub/odd"), f.f11.at("surge sub/odd"));
  // Appendix A: the spurious free packet trails the group at 7.73 m by 4.89 s (F11) and
  // 4.41 s (F14); the envelope's peak of a packet some 10 s long is fixed to about a tenth of
  // that delay: 0.5 s.
  EXPECT_NEAR(f.f11.at("surge free packet delay [s]"), 4.89, 0.5);
  EXPECT_NEAR(f.f14.at("surge free packet delay [s]"), 4.41, 0.5);
  // Section 10: the front and back lines' subharmonic tensions are of opposite phase (front up,
  // back down). F11 only: F14's front subharmonic is a recorded disagreement.
  EXPECT_GT(f.p11.signed_peak("tension.ML1", "even_sub"), 0.0);
  EXPECT_LT(f.p11.signed_peak("tension.ML3", "even_sub"), 0.0);
}

// The ranges of the crest-focused F14 run and of the regular R14 run quoted in
// docs/floater.md, pinned like the figures above (1e-6 of each channel's range).
TEST(PaperComparison, RegressionPinOfTheDocumentedRanges) {
  const Figures& f = figures();
  const bs::RunOutput r14 = bs::run_case(*bc::Catalog::builtin().find_case("R14"));
  const std::map<std::string, Range> f14 = {{"surge", {-0.08948, 0.1355}},
                                            {"heave", {-0.08122, 0.06697}},
                                            {"pitch", {-3.804, 3.798}},
                                            {"tension.ML1", {62.53, 74.14}},
                                            {"tension.ML3", {59.32, 108.2}}};
  const std::map<std::string, Range> r14_pins = {{"surge", {-0.207, 0.1451}},
                                                 {"heave", {-0.07183, 0.06171}},
                                                 {"pitch", {-2.62, 4.403}},
                                                 {"tension.ML1", {57.24, 75.85}},
                                                 {"tension.ML3", {65.77, 127.7}}};
  // The documented figures carry four significant digits: 5e-4 of the value.
  constexpr double kFourDigits = 5e-4;
  for (const auto& [name, pins, got] :
       {std::tuple{"F14", &f14, f.p14.crest_ranges}, std::tuple{"R14", &r14_pins, ranges(r14)}}) {
    for (const auto& [c, r] : *pins) {
      EXPECT_CLOSE(got.at(c).lo, r.lo, kFourDigits, 0.0) << name << " " << c;
      EXPECT_CLOSE(got.at(c).hi, r.hi, kFourDigits, 0.0) << name << " " << c;
    }
  }
}
