// Second-order bound waves and spurious free waves.
// Sources and tolerances:
//  - Stokes (1847) second order in finite depth (e.g. Dean & Dalrymple 1991, eq. 11.37):
//    eta2 = (k a^2 / 4) cosh(kh) (2 + cosh 2kh) / sinh^3(kh) cos 2(kx - wt). The diagonal
//    of the sum kernel is the same algebra in another form: agreement to 1e-12 relative
//    (round-off of the hyperbolic functions).
//  - Longuet-Higgins & Stewart (1964) set-down under a group, eta = -S_xx / (rho (g h - cg^2)),
//    S_xx = E (2 cg/c - 1/2): the difference kernel for two colinear components tends to
//    -g (2 cg/c - 1/2) / (g h - cg^2) as their frequency difference d omega -> 0. The kernel
//    approaches the limit linearly in d omega; at d omega / omega = 1e-4 the relative
//    difference is below 1e-3 (checked here with 2e-3).
//  - Second-order free-surface conditions, solved independently by finite differences of the
//    evaluated field (see WaveField tests) and the symmetry of the kernel.
//  - cosh_cosh_integral closed form against Gauss-Legendre quadrature (1e-12 relative).
#include "engine/waves/second_order.hpp"

#include <cmath>
#include <numbers>

#include "engine/waves/dispersion.hpp"
#include "engine/waves/focused_group.hpp"
#include "engine/waves/pair_table.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;

namespace {

double stokes_coefficient(double k, double h) {
  const double kh = k * h;
  return 0.25 * k * std::cosh(kh) * (2.0 + std::cosh(2.0 * kh)) / std::pow(std::sinh(kh), 3);
}

}  // namespace

TEST(SecondOrder, SumKernelDiagonalIsStokesSecondOrder) {
  constexpr double kStokesTol = 1e-12;
  const double h = 3.0;
  for (double kh : {0.5, 0.8, 1.0, 1.5, 2.0, 2.946, 3.5, 4.0, 5.0}) {
    const double k = kh / h;
    const double omega = bw::angular_frequency(k, h);
    const auto kern = bw::bound_pair_kernel(omega, k, 0.0, omega, k, 0.0, h, true);
    EXPECT_CLOSE(kern.sum.eta.real(), stokes_coefficient(k, h), kStokesTol, 0.0) << "kh " << kh;
    EXPECT_NEAR(kern.sum.eta.imag(), 0.0, 1e-14);
    EXPECT_EQ(kern.difference.eta, std::complex<double>(0.0, 0.0));
    // The Stokes potential: phi2 = (3/8) a^2 omega cosh 2k(z+h) / sinh^4(kh) sin 2 theta,
    // i.e. Phi at z = 0 equals -i (3/8) omega cosh(2kh) / sinh^4(kh).
    const double phi_stokes = 0.375 * omega * std::cosh(2.0 * kh) / std::pow(std::sinh(kh), 4);
    EXPECT_CLOSE(-kern.sum.potential.imag(), phi_stokes, kStokesTol, 0.0) << "kh " << kh;
    EXPECT_CLOSE(kern.sum.wave_number, 2.0 * k, 1e-15, 0.0);
  }
}

TEST(SecondOrder, DifferenceKernelHasTheLonguetHigginsStewartSetDownLimit) {
  constexpr double kSetDownTol = 2e-3;
  const double h = 3.0, g = bw::kGravity;
  for (double kh : {0.5, 1.0, 2.0, 2.397, 3.0}) {
    const double k = kh / h;
    const double omega = bw::angular_frequency(k, h);
    const double c = omega / k, cg = bw::group_speed(k, h);
    const double limit = -g * (2.0 * cg / c - 0.5) / (g * h - cg * cg);
    const double omega2 = omega * (1.0 + 1e-4);
    const double k2 = bw::wave_number(omega2, h);
    const auto kern = bw::bound_pair_kernel(omega2, k2, 0.0, omega, k, 0.0, h, false);
    EXPECT_CLOSE(kern.difference.eta.real(), limit, kSetDownTol, 0.0) << "kh " << kh;
    EXPECT_LT(kern.difference.eta.real(), 0.0);  // a set-down, not a set-up
  }
}

TEST(SecondOrder, KernelIsSymmetricAndDependsOnlyOnTheDirectionDifference) {
  const double h = 3.0;
  const double w1 = 3.1, w2 = 4.4;
  const double k1 = bw::wave_number(w1, h), k2 = bw::wave_number(w2, h);
  const auto a = bw::bound_pair_kernel(w2, k2, 0.5, w1, k1, 0.2, h, false);
  const auto b = bw::bound_pair_kernel(w2, k2, -0.1, w1, k1, 0.2, h, false);  // same |delta|
  EXPECT_CLOSE(a.sum.eta.real(), b.sum.eta.real(), 1e-13, 0.0);
  EXPECT_CLOSE(a.difference.eta.real(), b.difference.eta.real(), 1e-13, 0.0);
  // Sum kernel symmetric in the two components.
  const auto c = bw::bound_pair_kernel(w1, k1, 0.2, w2, k2, 0.5, h, false);
  EXPECT_CLOSE(a.sum.eta.real(), c.sum.eta.real(), 1e-13, 0.0);
  EXPECT_CLOSE(a.sum.potential.imag(), c.sum.potential.imag(), 1e-13, 0.0);
}

TEST(SecondOrder, DeepWaterSumKernelOfColinearPairs) {
  // Deep water (kh >> 1): the colinear sum kernel is (k_n + k_m)/2 ... per unordered pair
  // combined, i.e. a_n a_m (k_n + k_m) / 2 cos(theta_n + theta_m) (Longuet-Higgins 1963).
  constexpr double kDeepTol = 1e-9;
  const double h = 200.0;
  const double w1 = 4.0, w2 = 5.0;
  const double k1 = bw::wave_number(w1, h), k2 = bw::wave_number(w2, h);
  const auto kern = bw::bound_pair_kernel(w2, k2, 0.0, w1, k1, 0.0, h, false);
  EXPECT_CLOSE(kern.sum.eta.real(), 0.5 * (k1 + k2), kDeepTol, 0.0);
  // and the difference kernel -(k_n - k_m)/2 ... (Longuet-Higgins 1963, deep water).
  EXPECT_CLOSE(kern.difference.eta.real(), -0.5 * (k2 - k1), kDeepTol, 0.0);
}

TEST(SecondOrder, PaddleIntegralsMatchALongDoubleQuadrature) {
  // detail::paddle_integrals (the flap's J1, J2 of docs/waves.md's free waves) in closed form
  // against 4000 panels of 8-point Gauss-Legendre in long double on the integrands as written,
  //   J1 = int_l^h ((s - l)/d) C_k C_K ds,  J2 = int_l^h (1/d) S_k C_K ds,
  // for the DHI basin (h = 3 m, hinge 1.5 m) and wave numbers from long waves to the highest
  // free-wave bins, equal ones (the cross terms' rate k - K is zero) and nearly equal ones (the
  // series branch). Relative tolerance 1e-13 (5.7e-16 measured; the panel rule's own error is
  // below 1e-18 for rates up to 2 x 60 rad/m over 1.5 m).
  const long double x[4] = {0.1834346424956498049394761L, 0.5255324099163289858177390L,
                            0.7966664774136267395915539L, 0.9602898564975362316835609L};
  const long double w[4] = {0.3626837833783619829651504L, 0.3137066458778872873379622L,
                            0.2223810344533744705443560L, 0.1012285362903762591525314L};
  const double h = 3.0, l = 1.5;
  const long double d = h - l;
  for (const double k : {0.05, 0.3, 0.8, 0.80001, 2.0, 12.0, 30.0}) {
    for (const double big_k : {0.1, 0.5, 0.8, 3.0, 20.0, 60.0}) {
      long double j1 = 0.0L, j2 = 0.0L;
      const int panels = 4000;
      for (int p = 0; p < panels; ++p) {
        const long double a = l + d * p / panels, half = 0.5L * d / panels, mid = a + half;
        for (int i = 0; i < 8; ++i) {
          const long double s = mid + (i < 4 ? -x[i] : x[i - 4]) * half;
          const long double z = s - h;
          auto profile = [&](long double kk, long double sign) {
            return (expl(kk * z) + sign * expl(-kk * (z + 2.0L * h))) /
                   (1.0L + expl(-2.0L * kk * h));
          };
          const long double weight = w[i < 4 ? i : i - 4] * half;
          j1 += weight * (s - l) / d * profile(k, 1.0L) * profile(big_k, 1.0L);
          j2 += weight * profile(k, -1.0L) * profile(big_k, 1.0L) / d;
        }
      }
      const auto [c1, c2] = bw::detail::paddle_integrals(k, big_k, h, l);
      EXPECT_CLOSE(c1, static_cast<double>(j1), 1e-13, 0.0) << "k " << k << " K " << big_k;
      EXPECT_CLOSE(c2, static_cast<double>(j2), 1e-13, 0.0) << "k " << k << " K " << big_k;
    }
  }
}

TEST(SecondOrder, CoshCoshIntegralMatchesQuadrature) {
  const double h = 3.0;
  for (auto [a, b] : {std::pair{0.3, 0.3}, {2.0, 0.4}, {0.4, 2.0}, {16.0, 30.0}, {1e-6, 5.0}}) {
    // Composite Simpson, 20000 intervals: error ~ (h/n)^4 (a+b)^4 / 180, below 1e-12.
    const int n = 20000;
    const double ds = h / n;
    double sum = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double s = i * ds;
      const double f =
          bw::detail::cosh_profile(a, s - h, h) * bw::detail::cosh_profile(b, s - h, h);
      sum += (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0)) * f;
    }
    EXPECT_CLOSE(bw::detail::cosh_cosh_integral(a, b, h), sum * ds / 3.0, 1e-10, 0.0)
        << a << " " << b;
  }
}
