// Flap wavemaker transfer function.
// Sources and tolerances:
//  - Closed form of docs/waves.md / Dean & Dalrymple (1991) section 6.2 for a flap with
//    the hinge at height l: evaluated here independently as the propagating-mode projection
//    4 sinh(kh) k int_{-d}^{0} (1 + z/d) cosh k(z+h) dz / (sinh 2kh + 2kh) by Simpson
//    quadrature (1e-10 relative).
//  - Hinge-at-bed limit l = 0: Biesel's flap, H/S = 4 sinh(kh) (1 - cosh kh + kh sinh kh) /
//    (kh (sinh 2kh + 2kh)) (Dean & Dalrymple 1991 eq. 6.20): round-off (1e-12).
//  - docs/waves.md: about 0.93 at T = 2.02 s and 0.79 at T = 2.25 s for h = 3 m, l = 1.5 m
//    (two printed digits: +-0.005).
//  - Deep-water limit 2 (1 - 1/(kd)) for kh -> infinity (1e-9 at kh = 200).
#include "engine/waves/wavemaker.hpp"

#include <cmath>
#include <numbers>

#include "engine/waves/dispersion.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;

TEST(FlapTransfer, MatchesThePropagatingModeProjection) {
  const double h = 3.0;
  for (double l : {0.0, 0.5, 1.5, 2.5}) {
    const double d = h - l;
    for (double k : {0.2, 1.0, 3.0, 8.0}) {
      const int n = 4000;
      const double dz = d / n;
      double integral = 0.0;
      for (int i = 0; i <= n; ++i) {
        const double z = -d + i * dz;
        const double f = (1.0 + z / d) * std::cosh(k * (z + h));
        integral += (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0)) * f;
      }
      integral *= dz / 3.0;
      const double expected =
          4.0 * std::sinh(k * h) * k * integral / (std::sinh(2.0 * k * h) + 2.0 * k * h);
      EXPECT_CLOSE(bw::flap_transfer_function(k, h, l), expected, 1e-10, 0.0) << l << " " << k;
    }
  }
}

TEST(FlapTransfer, HingeAtBedIsBiesel) {
  const double h = 3.0;
  for (double k : {0.1, 0.5, 1.0, 2.0, 5.0}) {
    const double kh = k * h;
    const double biesel = 4.0 * std::sinh(kh) * (1.0 - std::cosh(kh) + kh * std::sinh(kh)) /
                          (kh * (std::sinh(2.0 * kh) + 2.0 * kh));
    EXPECT_CLOSE(bw::flap_transfer_function(k, h, 0.0), biesel, 1e-12, 0.0) << "kh " << kh;
  }
}

TEST(FlapTransfer, ThePaperBasin) {
  const double h = 3.0, l = 1.5;
  const double k202 = bw::wave_number(2.0 * std::numbers::pi / 2.02, h);
  const double k225 = bw::wave_number(2.0 * std::numbers::pi / 2.25, h);
  EXPECT_NEAR(bw::flap_transfer_function(k202, h, l), 0.93, 0.005);
  EXPECT_NEAR(bw::flap_transfer_function(k225, h, l), 0.79, 0.005);
  EXPECT_CLOSE(bw::flap_transfer_function(200.0 / h, h, l), 2.0 * (1.0 - 1.0 / (200.0 / h * 1.5)),
               1e-9, 0.0);
  EXPECT_THROW(bw::flap_transfer_function(1.0, h, 3.0), std::invalid_argument);
}

TEST(FlapTransfer, ObliqueStrokeIsReducedByCosTheta) {
  const bw::Basin basin;
  const double k = 1.0;
  const auto s0 = bw::flap_stroke_per_amplitude(k, 0.0, basin);
  const auto s30 = bw::flap_stroke_per_amplitude(k, std::numbers::pi / 6.0, basin);
  EXPECT_CLOSE(std::abs(s30), std::abs(s0) * std::cos(std::numbers::pi / 6.0), 1e-14, 0.0);
  EXPECT_NEAR(s0.real(), 0.0, 1e-15);  // stroke leads the elevation by 90 degrees
  EXPECT_CLOSE(s0.imag(), 1.0 / bw::flap_transfer_function(k, 3.0, 1.5), 1e-14, 0.0);
}
