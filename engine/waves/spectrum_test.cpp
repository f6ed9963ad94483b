// JONSWAP spectrum.
// Sources and tolerances:
//  - Definition: Hs = 4 sqrt(m0). m0 is re-integrated here with an independent rule (trapezoid
//    in f on a fine grid to 50 fp, tail above it added analytically as the f^-5 tail):
//    agreement 1e-5 relative (trapezoid error with 200000 points).
//  - Peak: S is maximal at fp = 1/Tp (found by golden-section search, 1e-6 relative).
//  - DNV-RP-C205 (2010) section 3.5.5: S_J = (1 - 0.287 ln gamma) S_PM gamma^r, i.e.
//    alpha ~ (1 - 0.287 ln gamma) (5/16) Hs^2 fp^4 (2 pi)^4 / g^2; the approximation is stated
//    as accurate to a few percent for 1 <= gamma <= 7: 3 % here.
#include "engine/waves/spectrum.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/waves/dispersion.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;

TEST(Jonswap, RecoversHsFromFourRootM0) {
  constexpr double kHsTol = 1e-5;
  for (const bw::JonswapSpectrum s :
       {bw::JonswapSpectrum{0.165, 2.024}, bw::JonswapSpectrum{0.218, 2.245},
        bw::JonswapSpectrum{2.0, 10.0, 1.0}, bw::JonswapSpectrum{1.0, 8.0, 7.0}}) {
    const double alpha = s.alpha();
    const double fp = 1.0 / s.tp;
    const int n = 200000;
    const double f_top = 50.0 * fp;
    const double df = f_top / n;
    double m0 = 0.0;
    for (int i = 1; i <= n; ++i) {
      const double f = i * df;
      m0 += (i == n ? 0.5 : 1.0) * s.density(f, alpha) * df;
    }
    m0 += s.density(f_top, alpha) * f_top / 4.0;  // int_ftop^inf C f^-5 = C f_top^-4 / 4
    EXPECT_CLOSE(4.0 * std::sqrt(m0), s.hs, kHsTol, 0.0) << "Hs " << s.hs << " Tp " << s.tp;
    EXPECT_CLOSE(4.0 * std::sqrt(s.m0()), s.hs, 1e-12, 0.0);
  }
}

TEST(Jonswap, PeaksAtOneOverTp) {
  constexpr double kPeakTol = 1e-6;
  for (double gamma : {1.0, 3.3, 7.0}) {
    const bw::JonswapSpectrum s{0.2, 2.245, gamma};
    const double alpha = s.alpha();
    double a = 0.2, b = 1.0;
    const double r = (std::sqrt(5.0) - 1.0) / 2.0;
    for (int it = 0; it < 200; ++it) {
      const double c = b - r * (b - a), d = a + r * (b - a);
      if (s.density(c, alpha) > s.density(d, alpha))
        b = d;
      else
        a = c;
    }
    EXPECT_CLOSE(1.0 / (0.5 * (a + b)), s.tp, kPeakTol, 0.0) << "gamma " << gamma;
  }
}

TEST(Jonswap, AlphaAgreesWithTheDnvNormalisation) {
  constexpr double kDnvTol = 0.03;
  for (double gamma : {1.0, 2.0, 3.3, 5.0}) {
    const bw::JonswapSpectrum s{0.218, 2.245, gamma};
    const double fp = 1.0 / s.tp, g = bw::kGravity;
    const double dnv = (1.0 - 0.287 * std::log(gamma)) * 5.0 / 16.0 * s.hs * s.hs *
                       std::pow(fp, 4) * std::pow(2.0 * std::numbers::pi, 4) / (g * g);
    EXPECT_CLOSE(s.alpha(), dnv, kDnvTol, 0.0) << "gamma " << gamma;
  }
}

TEST(Jonswap, RejectsBadFieldsNamingThem) {
  try {
    bw::JonswapSpectrum{0.2, -1.0}.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tp"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(bw::JonswapSpectrum({0.0, 2.0}).validate(), std::invalid_argument);
  EXPECT_THROW(bw::JonswapSpectrum({0.2, 2.0, 0.5}).validate(), std::invalid_argument);
  EXPECT_NO_THROW(bw::JonswapSpectrum({0.2, 2.0}).validate());
}
