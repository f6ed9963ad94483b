// The shipped catalogue against the paper: Aliyar et al. (2024), Table 1 (gauges) and
// Table 2 (test matrix), and the steepness figures of section 10 (2.57 %, 3.1 %, 3.7 %).
//
// The derived columns are computed (deep-water kp = (2 pi/Tp)^2/g with g = 9.81, as the
// table uses) and compared with the printed values to their printed digits: tolerance =
// half a unit of the last printed digit plus kTableKpSlack relative. The slack is needed
// because the printed kp*h column is not exactly (2 pi/Tp)^2 h/g of the printed Tp: for F14
// it gives 2.3953 where the table prints 2.397 (0.07 %), which is what a Tp rounded to
// 4 digits in the table (2.2443 s -> 2.245 s) produces. Two printed figures disagree with
// the table's own other columns by more and are checked with a documented wider bound:
//  - R14 kp*eta_peak: printed 0.0889, computed 0.0870 (kp 0.7984 x eta_peak = H/2 = 0.109;
//    the printed eta_peak 0.11 gives 0.0878): 2.1 %, checked at 2.5 %.
//  - F11 steepness: the text's 2.57 % where Hs/Lp = 0.165/6.396 = 2.580 %; 3.1 % and 3.7 %
//    for m1F11 and m2F11 agree to their digits. Checked to one unit of the last digit.
#include <cmath>
#include <numbers>
#include <string>

#include "engine/cases/catalog.hpp"
#include "engine/cases/derived.hpp"
#include "tests/testing/closeness.hpp"

namespace bc = basintwin::cases;

namespace {

constexpr double kTableKpSlack = 1e-3;  // relative; see the file header

struct TableRow {
  const char* name;
  double hs, eta_peak, tp, kp_eta_peak, kp_h, phase, sigma;
  int eta_digits_decimals;  // decimals printed for kp*eta_peak
};

// Table 2 as printed.
const TableRow kTable2[] = {
    {"F11", 0.165, 0.196, 2.024, 0.192, 2.946, 0, 0, 3},
    {"F11i", 0.165, 0.196, 2.024, 0.192, 2.946, 180, 0, 3},
    {"F11s", 0.165, 0.196, 2.024, 0.192, 2.946, 0, 20, 3},
    {"F11si", 0.165, 0.196, 2.024, 0.192, 2.946, 180, 20, 3},
    {"m1F11", 0.198, 0.235, 2.024, 0.231, 2.946, 0, 0, 3},
    {"m1F11i", 0.198, 0.235, 2.024, 0.231, 2.946, 180, 0, 3},
    {"m1F11s", 0.198, 0.235, 2.024, 0.231, 2.946, 0, 20, 3},
    {"m1F11si", 0.198, 0.235, 2.024, 0.231, 2.946, 180, 20, 3},
    {"m2F11", 0.238, 0.282, 2.024, 0.277, 2.946, 0, 0, 3},
    {"m2F11i", 0.238, 0.282, 2.024, 0.277, 2.946, 180, 0, 3},
    {"R14", 0.218, 0.11, 2.245, 0.0889, 2.397, 0, 0, 4},
    {"F14", 0.218, 0.245, 2.245, 0.196, 2.397, 0, 0, 3},
    {"F14i", 0.218, 0.245, 2.245, 0.196, 2.397, 180, 0, 3},
    {"F14s", 0.218, 0.245, 2.245, 0.196, 2.397, 0, 20, 3},
    {"F14si", 0.218, 0.245, 2.245, 0.196, 2.397, 180, 20, 3},
};

double printed_tolerance(double printed, int decimals) {
  return 0.5 * std::pow(10.0, -decimals) + kTableKpSlack * std::abs(printed);
}

}  // namespace

TEST(Catalog, HasEveryRowOfTable2InOrder) {
  const auto& catalog = bc::Catalog::builtin();
  ASSERT_EQ(catalog.cases().size(), std::size(kTable2));
  for (std::size_t i = 0; i < std::size(kTable2); ++i) {
    EXPECT_EQ(catalog.cases()[i].name, kTable2[i].name);
  }
}

TEST(Catalog, InputColumnsMatchTable2) {
  const auto& catalog = bc::Catalog::builtin();
  for (const auto& row : kTable2) {
    SCOPED_TRACE(row.name);
    const bc::CaseSpec* c = catalog.find_case(row.name);
    ASSERT_NE(c, nullptr);
    const auto d = bc::derive(*c);
    EXPECT_DOUBLE_EQ(d.period, row.tp);
    EXPECT_DOUBLE_EQ(c->wave.phase_deg, row.phase);
    EXPECT_DOUBLE_EQ(c->wave.spreading_deg, row.sigma);
    EXPECT_DOUBLE_EQ(c->basin.depth, 3.0);
    if (c->wave.type == bc::WaveType::kFocused) {
      EXPECT_DOUBLE_EQ(c->wave.hs, row.hs);
      EXPECT_DOUBLE_EQ(c->wave.focus_amplitude, row.eta_peak);
      EXPECT_DOUBLE_EQ(c->wave.focus_time, 30.0);
    } else {
      // R14: the regular wave's height is the sea state's Hs; eta_peak = H/2 = 0.109,
      // printed to two digits as 0.11.
      EXPECT_EQ(c->wave.type, bc::WaveType::kRegular);
      EXPECT_DOUBLE_EQ(c->wave.height, row.hs);
      EXPECT_NEAR(d.eta_peak, row.eta_peak, 0.005);
    }
  }
}

TEST(Catalog, DerivedColumnsMatchTable2ToPrintedDigits) {
  const auto& catalog = bc::Catalog::builtin();
  for (const auto& row : kTable2) {
    SCOPED_TRACE(row.name);
    const auto d = bc::derive(*catalog.find_case(row.name));
    EXPECT_NEAR(d.kp_h, row.kp_h, printed_tolerance(row.kp_h, 3));
    if (std::string(row.name) == "R14") {
      constexpr double kR14PrintedDiscrepancy = 0.025;  // see the file header
      EXPECT_NEAR(d.kp_eta_peak, row.kp_eta_peak, kR14PrintedDiscrepancy * row.kp_eta_peak);
    } else {
      EXPECT_NEAR(d.kp_eta_peak, row.kp_eta_peak,
                  printed_tolerance(row.kp_eta_peak, row.eta_digits_decimals));
    }
  }
}

TEST(Catalog, SteepnessOfSection10) {
  const auto& catalog = bc::Catalog::builtin();
  // 2.57 % (one unit of the last digit: see the file header), 3.1 % and 3.7 %.
  EXPECT_NEAR(100.0 * bc::derive(*catalog.find_case("F11")).steepness, 2.57, 0.01);
  EXPECT_NEAR(100.0 * bc::derive(*catalog.find_case("m1F11")).steepness, 3.1, 0.05);
  EXPECT_NEAR(100.0 * bc::derive(*catalog.find_case("m2F11")).steepness, 3.7, 0.05);
  // Finite-depth kp is larger than the deep-water one at kp h ~ 3 (tanh < 1).
  const auto f11 = bc::derive(*catalog.find_case("F11"));
  EXPECT_GT(f11.kp_finite, f11.kp_deep);
  // Independently of the engine's Newton iteration: bisection on the dispersion relation
  // omega^2 = g k tanh(k h), whose left side grows with k. The root lies between the
  // deep-water kp (tanh < 1 makes it too small) and omega^2 / (g tanh(kp_deep h)).
  const auto* f11_case = catalog.find_case("F11");
  const double omega = 2.0 * std::numbers::pi / f11_case->wave.tp;
  const double h = f11_case->basin.depth;
  const double g = 9.81;  // the paper's, as in the file header
  const auto excess = [&](double k) { return g * k * std::tanh(k * h) - omega * omega; };
  double lo = omega * omega / g, hi = omega * omega / (g * std::tanh(lo * h));
  ASSERT_LT(excess(lo), 0.0);
  ASSERT_GT(excess(hi), 0.0);
  for (int i = 0; i < 200 && hi - lo > 0.0; ++i) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) < 0.0 ? lo : hi) = mid;
  }
  // Both solve the same equation in double precision: agreement to a few ulps.
  constexpr double kRootRel = 1e-13;
  EXPECT_CLOSE(f11.kp_finite, 0.5 * (lo + hi), kRootRel, 0.0);
  EXPECT_NEAR(f11.kp_finite, 0.98762, 5e-6);  // the same root, to five digits, for the reader
}

TEST(Catalog, GaugesOfTable1) {
  const auto* basin = bc::Catalog::builtin().find_basin("dhi-deep-water-basin");
  ASSERT_NE(basin, nullptr);
  EXPECT_DOUBLE_EQ(basin->width, 30.0);
  EXPECT_DOUBLE_EQ(basin->length, 20.0);
  EXPECT_DOUBLE_EQ(basin->hinge_height, 1.5);
  EXPECT_DOUBLE_EQ(basin->beach_length, 6.0);
  EXPECT_DOUBLE_EQ(basin->floater_x, 7.73);
  EXPECT_DOUBLE_EQ(basin->floater_y, 15.0);
  ASSERT_EQ(basin->gauges.size(), 11u);
  const auto* wg9 = basin->find_gauge("WG9");
  ASSERT_NE(wg9, nullptr);
  EXPECT_DOUBLE_EQ(wg9->x, 6.98);
  EXPECT_DOUBLE_EQ(wg9->y, 18.8);
  const auto* wg5 = basin->find_gauge("WG5");
  ASSERT_NE(wg5, nullptr);
  EXPECT_FALSE(wg5->present);
  // A catalogue case records every gauge with a position: ten of the eleven.
  EXPECT_EQ(bc::Catalog::builtin().find_case("F14")->gauges.size(), 10u);
}

TEST(Catalog, DefaultDiscretisationDoesNotRepeatWithinTheRun) {
  for (const auto& c : bc::Catalog::builtin().cases()) {
    if (c.wave.type != bc::WaveType::kFocused) continue;
    SCOPED_TRACE(c.name);
    const double df = (c.wave.f_max_hz - c.wave.f_min_hz) / (c.wave.n_frequencies - 1);
    EXPECT_GE(1.0 / df, c.duration);
    EXPECT_LT(c.wave.f_min_hz, 1.0 / c.wave.tp);
    EXPECT_GT(c.wave.f_max_hz, 1.0 / c.wave.tp);
    EXPECT_EQ(c.wave.n_directions, c.wave.spreading_deg > 0.0 ? 15 : 1);
  }
}

TEST(Catalog, PhaseTwinsDifferOnlyByPhase) {
  const auto& catalog = bc::Catalog::builtin();
  for (const auto& [crest, trough] :
       {std::pair{"F11", "F11i"}, std::pair{"F14s", "F14si"}, std::pair{"m1F11s", "m1F11si"}}) {
    bc::CaseSpec a = *catalog.find_case(crest);
    bc::CaseSpec b = *catalog.find_case(trough);
    EXPECT_DOUBLE_EQ(b.wave.phase_deg - a.wave.phase_deg, 180.0);
    b.wave.phase_deg = a.wave.phase_deg;
    b.name = a.name;
    b.description = a.description;
    EXPECT_EQ(bc::canonical_text(a), bc::canonical_text(b));
  }
}
