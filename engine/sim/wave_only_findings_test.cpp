// The paper's wave-only findings (Aliyar et al. 2024, section 5) reproduced by the engine for
// the F11 and F14 crest/trough pairs in `flap` generation, decomposed at WG9 (x = 6.98 m,
// y = 18.8 m), the probe the paper uses:
//  - the odd harmonics dominate: "linear harmonics, together with other odd harmonics, account
//    for 92 % of the measured free surface elevation";
//  - the even subharmonic set-down is small, "about 2 % of the maximum amplitude of odd
//    harmonics", and "F14 exhibits twice the setdown compared to F11";
//  - the superharmonics reach "about 10 % of the maximum amplitude of odd harmonics", similar
//    in F11 and F14.
// The paper's figures are rounded statements about a measured record, so the bounds below are
// deliberately wide (named constants, with the reason); the measured values are printed by the
// test and recorded in docs/waves.md. Each ratio is peak |part| / peak |odd| over the record.
// Measured on 2026-12-13 (physics revision 1): F11 even_sub 3.8 %, even_super 15.9 %; F14
// even_sub 4.6 %, even_super 15.7 %; F14/F11 set-down 1.5. The engine's set-down is about twice
// the paper's "about 2 %" and its superharmonics about 1.6 times "about 10 %": the bound
// sum-frequency field of the model's broad band (0.5 fp .. 2.5 fp) and of an ideal flap that
// reproduces the high-frequency tail exactly is larger than what the basin measured.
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

// "about 2 %": accept a factor of 2.5 either way (0.8 % .. 5 %): the set-down at a probe 3.8 m
// off the focus depends on the spreading of the group and on the cut-off.
constexpr double kSubMin = 0.008, kSubMax = 0.05;
// "twice the setdown": F14/F11 between 1.3 and 3.
constexpr double kSubRatioMin = 1.3, kSubRatioMax = 3.0;
// "about 10 %": 5 % .. 20 %.
constexpr double kSuperMin = 0.05, kSuperMax = 0.20;
// Odd part dominates: its peak is at least 80 % of the total record's peak.
constexpr double kOddShareMin = 0.8;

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
  std::printf("%s/%s at WG9: odd peak %.4f m, total peak %.4f m, even_sub %.2f %%, even_super %.2f %% of odd\n",
              crest_name, trough_name, f.odd_peak, f.total_peak, 100.0 * f.sub_ratio,
              100.0 * f.super_ratio);
  return f;
}

}  // namespace

TEST(WaveOnlyFindings, F11AndF14AtWG9MatchSection5) {
  const Findings f11 = wave_only_findings("F11", "F11i");
  const Findings f14 = wave_only_findings("F14", "F14i");
  for (const Findings& f : {f11, f14}) {
    EXPECT_GE(f.odd_peak / f.total_peak, kOddShareMin);
    EXPECT_GE(f.sub_ratio, kSubMin);
    EXPECT_LE(f.sub_ratio, kSubMax);
    EXPECT_GE(f.super_ratio, kSuperMin);
    EXPECT_LE(f.super_ratio, kSuperMax);
  }
  const double setdown_ratio = (f14.sub_ratio * f14.odd_peak) / (f11.sub_ratio * f11.odd_peak);
  std::printf("F14/F11 set-down ratio at WG9: %.2f\n", setdown_ratio);
  EXPECT_GE(setdown_ratio, kSubRatioMin);
  EXPECT_LE(setdown_ratio, kSubRatioMax);
}
