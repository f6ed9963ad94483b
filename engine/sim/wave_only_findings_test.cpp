// The paper's wave-only findings (Aliyar et al. 2024, section 5) reproduced by the engine for
// the F11 and F14 crest/trough pairs in `flap` generation, decomposed at WG9 (x = 6.98 m,
// y = 18.8 m), the probe the paper uses:
//  - the odd harmonics dominate: "linear harmonics, together with other odd harmonics, account
//    for 92 % of the measured free surface elevation";
//  - the even subharmonic set-down is small, "about 2 % of the maximum amplitude of odd
//    harmonics", and "F14 exhibits twice the setdown compared to F11";
//  - the superharmonics reach "about 10 % of the maximum amplitude of odd harmonics", similar
//    in F11 and F14.
// Two kinds of check, kept apart (the same convention as paper_comparison_test.cpp):
//  - what agrees with the paper within a stated tolerance (`...AgreeWithSection5`): the odd
//    part dominates, F14's set-down is larger than F11's, the superharmonics are similar in
//    both groups;
//  - a regression pin of the engine's own ratios (`RegressionPin...`, 1e-6 relative, no
//    independent source), beside the record of where they disagree with the paper:
//
// | figure at WG9 | F11 engine | F14 engine | the paper |
// |---|---|---|---|
// | odd peak / total peak | 91.7 % | 91.2 % | odd harmonics "account for 92 %" (agrees) |
// | even_sub / odd | 3.84 % | 4.57 % | about 2 % |
// | F14 / F11 set-down | 1.52 | | twice |
// | even_super / odd | 15.9 % | 15.7 % | about 10 % |
//
// The reason believed: the bound second-order field of the model's broad band (0.5 fp .. 2.5 fp)
// and of a flap that reproduces the high-frequency tail exactly is larger than what the basin
// measured at its probe (a real paddle and its servo roll off the tail; not verified). The
// set-down at a probe 3.8 m off the focus
// also depends on the group's spreading and on the sub/super cut-off. What settles it: the
// OpenFOAM tank driven by the same paddle signal (a fully nonlinear, independent field).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/analysis/separation.hpp"
#include "engine/cases/catalog.hpp"
#include "engine/sim/wave_run.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
namespace bc = basintwin::cases;
namespace bs = basintwin::sim;

namespace {

// "account for 92 %": the odd peak is 92 % of the total record's peak at the probe, read as
// 87-97 % (a rounded figure of a measured record).
constexpr double kOddShareMin = 0.87, kOddShareMax = 0.97;
// "F14 exhibits twice the setdown": at least larger (the factor is a recorded disagreement).
constexpr double kSetDownGrowthMin = 1.0;
// "show similar results in both F11 and F14": the two superharmonic ratios within 20 % of
// each other.
constexpr double kSuperSimilarity = 0.2;
// The engine's own figures: deterministic runs, the vector and scalar kinematics paths differ
// by ~1e-12.
constexpr double kPinRel = 1e-6;

double peak(const std::vector<double>& x) {
  double p = 0.0;
  for (double v : x) p = std::max(p, std::abs(v));
  return p;
}

struct Findings {
  double odd_peak, total_peak, sub_ratio, super_ratio;
};

Findings wave_only_findings(const char* crest_name, const char* trough_name) {
  const auto& catalog = bc::Catalog::builtin();
  bc::CaseSpec crest = *catalog.find_case(crest_name);
  bc::CaseSpec trough = *catalog.find_case(trough_name);
  crest.gauges = trough.gauges = {"WG9"};
  const auto a = bs::run_wave_only(crest);
  const auto b = bs::run_wave_only(trough);
  const auto& x0 = *a.find("eta.WG9");
  const auto& x180 = *b.find("eta.WG9");
  const auto filter = ba::resolve_split_filter({}, 1.0 / crest.wave.tp);
  const auto parts = ba::separate_two_phase(x0, x180, a.dt, filter);
  Findings f{};
  f.odd_peak = peak(parts.odd);
  f.total_peak = peak(x0);
  f.sub_ratio = peak(parts.even_sub) / f.odd_peak;
  f.super_ratio = peak(parts.even_super) / f.odd_peak;
  std::printf(
      "%s/%s at WG9: odd peak %.9g m, total peak %.9g m, even_sub %.9g, even_super %.9g of odd\n",
      crest_name, trough_name, f.odd_peak, f.total_peak, f.sub_ratio, f.super_ratio);
  return f;
}

const Findings& f11() {
  static const Findings f = wave_only_findings("F11", "F11i");
  return f;
}
const Findings& f14() {
  static const Findings f = wave_only_findings("F14", "F14i");
  return f;
}
double setdown_growth() {
  return (f14().sub_ratio * f14().odd_peak) / (f11().sub_ratio * f11().odd_peak);
}

}  // namespace

TEST(WaveOnlyFindings, F11AndF14AtWG9AgreeWithSection5) {
  for (const Findings* f : {&f11(), &f14()}) {
    EXPECT_GE(f->odd_peak / f->total_peak, kOddShareMin);
    EXPECT_LE(f->odd_peak / f->total_peak, kOddShareMax);
  }
  std::printf("F14/F11 set-down ratio at WG9: %.2f\n", setdown_growth());
  EXPECT_GT(setdown_growth(), kSetDownGrowthMin);
  EXPECT_CLOSE(f14().super_ratio, f11().super_ratio, kSuperSimilarity, 0.0);
}

TEST(WaveOnlyFindings, RegressionPinOfTheWG9Ratios) {
  EXPECT_CLOSE(f11().odd_peak, 0.184485038, kPinRel, 0.0);
  EXPECT_CLOSE(f11().total_peak, 0.20121065, kPinRel, 0.0);
  EXPECT_CLOSE(f11().sub_ratio, 0.0384058422, kPinRel, 0.0);
  EXPECT_CLOSE(f11().super_ratio, 0.159326403, kPinRel, 0.0);
  EXPECT_CLOSE(f14().odd_peak, 0.235303702, kPinRel, 0.0);
  EXPECT_CLOSE(f14().total_peak, 0.257901328, kPinRel, 0.0);
  EXPECT_CLOSE(f14().sub_ratio, 0.0456709363, kPinRel, 0.0);
  EXPECT_CLOSE(f14().super_ratio, 0.156495293, kPinRel, 0.0);
}
