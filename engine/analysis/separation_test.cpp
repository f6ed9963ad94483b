// Two- and four-phase harmonic separation of one channel: known answers.
// Source: the weakly nonlinear expansion X_psi = c + L_psi + alpha L_psi^2 + beta L_psi^3
// (+ gamma |L_psi| L_psi, drag-like) of a linear focused group L_psi built with the engine's
// phase convention (test_signals.hpp). Analytically:
//   odd = L + beta L^3 + gamma |L| L, even = c + alpha L^2 (exact: pointwise arithmetic);
//   even_sub = c + alpha |Z|^2 / 2, even_super = alpha Re(Z^2) / 2 (exact for a record that
//   is periodic and whose difference and sum bands lie outside the filter's transition);
//   h0 = c + alpha |Z|^2/2, h1 = L + 3 beta |Z|^2 Re Z / 4, h2 = alpha Re(Z^2)/2,
//   h3 = beta Re(Z^3)/4.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <vector>

#include "engine/analysis/separation.hpp"
#include "engine/analysis/test_signals.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
namespace bat = basintwin::analysis::testing;
namespace bt = basintwin::testing;

namespace {

// Round-off of sums of ~30 components and of FFTs of a few thousand samples, relative to
// the range of each part.
constexpr double kRoundOffOfRange = 1e-11;

constexpr double kMean = 0.02, kAlpha = 0.3, kBeta = -0.15, kGamma = 0.1;

// 2048 samples at 0.05 s: a 102.4 s record; components on whole periods of the record from
// 0.35 to 0.65 Hz (so the difference band is 0..0.3 Hz, the sum band 0.7..1.3 Hz, the default
// transition 0.375..0.625 Hz lies in the gap).
constexpr std::size_t kN = 2048;
constexpr double kDt = 0.05;

bat::Group periodic_group() {
  const double df = 1.0 / (kN * kDt);
  return bat::gaussian_group(0.5, 0.08, 36 * df, 66 * df, df, 1.0, 50.0);
}

std::vector<double> map(const std::vector<std::complex<double>>& z,
                        double (*f)(std::complex<double>)) {
  std::vector<double> out(z.size());
  for (std::size_t j = 0; j < z.size(); ++j) out[j] = f(z[j]);
  return out;
}

}  // namespace

TEST(Separation, SplitOptionDefaultsAreValidAndBadOnesNamed) {
  EXPECT_NO_THROW(ba::SplitOptions{}.validate());
  ba::SplitOptions o;
  o.cutoff_factor = 2.5;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cutoff_factor = 2.5"), std::string::npos) << e.what();
  }
  o = {};
  o.transition_fraction = -0.1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_THROW(ba::resolve_split_filter({}, 0.0), std::invalid_argument);  // nothing to tie to
  const auto f = ba::resolve_split_filter({}, 0.5);
  EXPECT_EQ(f.cutoff_hz, 0.5);
  EXPECT_EQ(f.transition_width_hz, 0.25);
  ba::SplitOptions explicit_cut;
  explicit_cut.cutoff_hz = 0.3;
  EXPECT_EQ(ba::resolve_split_filter(explicit_cut, 0.5).cutoff_hz, 0.3);
}

TEST(Separation, TwoPhaseKnownAnswer) {
  const auto g = periodic_group();
  const auto z0 = bat::analytic_record(g, 0.0, kN, kDt);
  const auto z180 = bat::analytic_record(g, 180.0, kN, kDt);
  const auto crest = bat::weakly_nonlinear(z0, kMean, kAlpha, kBeta, kGamma);
  const auto trough = bat::weakly_nonlinear(z180, kMean, kAlpha, kBeta, kGamma);

  std::vector<double> odd(kN), even(kN), sub(kN), super(kN);
  for (std::size_t j = 0; j < kN; ++j) {
    const double l = z0[j].real();
    odd[j] = l + kBeta * l * l * l + kGamma * std::abs(l) * l;
    even[j] = kMean + kAlpha * l * l;
    sub[j] = kMean + 0.5 * kAlpha * std::norm(z0[j]);
    super[j] = 0.5 * kAlpha * (z0[j] * z0[j]).real();
  }
  const auto filter = ba::resolve_split_filter({}, 0.5);
  const auto parts = ba::separate_two_phase(crest, trough, kDt, filter);
  const bt::ArrayTolerance tol{0.0, 0.0, kRoundOffOfRange};
  EXPECT_TRUE(bt::ArraysClose(parts.odd, odd, tol));
  EXPECT_TRUE(bt::ArraysClose(parts.even, even, tol));
  EXPECT_TRUE(bt::ArraysClose(parts.even_sub, sub, tol));
  EXPECT_TRUE(bt::ArraysClose(parts.even_super, super, tol));
  for (std::size_t j = 0; j < kN; ++j) {
    EXPECT_DOUBLE_EQ(parts.even_sub[j] + parts.even_super[j], parts.even[j]) << j;
  }
}

TEST(Separation, SubSuperSplitOfATransientGroupOnAPaddedLength) {
  // A group quiet at both ends of a 12001-sample record (not periodic over it: components on a
  // grid four times finer than the record's bins, and the padded FFT path). Its difference
  // band ends at 0.3 Hz and its sum band starts at 0.7 Hz, outside the transition
  // 0.375..0.625 Hz, so the only leakage is through the record ends. The spectrum is a
  // Gaussian (sigma = 0.025 Hz) truncated at 6 sigma (tails of 1.5e-8 of the peak), its
  // envelope a Gaussian of 6.4 s, e^-44 of its peak 60 s from the focus at the record ends.
  // Tolerance: 1e-9 of the range covers round-off over 12001 samples with room to spare.
  constexpr double kTransientTolOfRange = 1e-9;
  const std::size_t n = 12001;
  const double dt = 0.01;
  const auto g = bat::gaussian_group(0.5, 0.025, 0.35, 0.65, 1.0 / (4 * n * dt), 0.1, 60.0);
  const auto z0 = bat::analytic_record(g, 0.0, n, dt);
  const auto z180 = bat::analytic_record(g, 180.0, n, dt);
  const auto parts = ba::separate_two_phase(bat::weakly_nonlinear(z0, 0.0, kAlpha, 0.0),
                                            bat::weakly_nonlinear(z180, 0.0, kAlpha, 0.0), dt,
                                            ba::resolve_split_filter({}, 0.5));
  std::vector<double> sub(n), super(n);
  for (std::size_t j = 0; j < n; ++j) {
    sub[j] = 0.5 * kAlpha * std::norm(z0[j]);
    super[j] = 0.5 * kAlpha * (z0[j] * z0[j]).real();
  }
  EXPECT_TRUE(bt::ArraysClose(parts.even_sub, sub, {0.0, 0.0, kTransientTolOfRange}));
  EXPECT_TRUE(bt::ArraysClose(parts.even_super, super, {0.0, 0.0, kTransientTolOfRange}));
}

TEST(Separation, LeakageIsTheFilterGain) {
  // A pure tone of the even part inside the transition band keeps the gain G(f) in even_sub
  // and 1 - G(f) in even_super: the documented leakage.
  const double df = 1.0 / (kN * kDt);
  const double f = 48 * df;  // 0.46875 Hz, inside 0.375..0.625 Hz
  std::vector<double> even(kN);
  for (std::size_t j = 0; j < kN; ++j) even[j] = std::cos(2 * std::numbers::pi * f * j * kDt);
  const auto filter = ba::resolve_split_filter({}, 0.5);
  const auto split = ba::split_even(even, kDt, filter);
  const double g = filter.gain()(f);
  ASSERT_GT(g, 0.1);
  ASSERT_LT(g, 0.9);
  std::vector<double> expected_sub(kN);
  for (std::size_t j = 0; j < kN; ++j) expected_sub[j] = g * even[j];
  EXPECT_TRUE(bt::ArraysClose(split.sub, expected_sub, {0.0, 0.0, kRoundOffOfRange}));
}

TEST(Separation, FourPhaseKnownAnswer) {
  const auto g = periodic_group();
  std::vector<std::vector<double>> x;
  for (double psi : {0.0, 90.0, 180.0, 270.0}) {
    x.push_back(bat::weakly_nonlinear(bat::analytic_record(g, psi, kN, kDt), kMean, kAlpha, kBeta));
  }
  const auto z = bat::analytic_record(g, 0.0, kN, kDt);
  std::vector<double> h0(kN), h1(kN), h2(kN), h3(kN);
  for (std::size_t j = 0; j < kN; ++j) {
    const double m2 = std::norm(z[j]);
    h0[j] = kMean + 0.5 * kAlpha * m2;
    h1[j] = z[j].real() + 0.75 * kBeta * m2 * z[j].real();
    h2[j] = 0.5 * kAlpha * (z[j] * z[j]).real();
    h3[j] = 0.25 * kBeta * (z[j] * z[j] * z[j]).real();
  }
  const auto p = ba::separate_four_phase(x[0], x[1], x[2], x[3]);
  const bt::ArrayTolerance tol{0.0, 0.0, kRoundOffOfRange};
  EXPECT_TRUE(bt::ArraysClose(p.h0, h0, tol));
  EXPECT_TRUE(bt::ArraysClose(p.h1, h1, tol));
  EXPECT_TRUE(bt::ArraysClose(p.h2, h2, tol));
  EXPECT_TRUE(bt::ArraysClose(p.h3, h3, tol));
  (void)map;
}

TEST(Separation, FourPhaseSignConventionOnSingleHarmonics) {
  // One component cos(-omega t + psi) and its pure third harmonic cos(3(-omega t + psi)):
  // with the wrong sign of the H terms the first would land in h3 and the second in h1.
  const std::size_t n = 1024;
  const double omega = 2 * std::numbers::pi * 10 / (n * kDt);
  std::vector<std::vector<double>> lin, third;
  for (double psi_deg : {0.0, 90.0, 180.0, 270.0}) {
    const double psi = psi_deg * std::numbers::pi / 180;
    std::vector<double> a(n), b(n);
    for (std::size_t j = 0; j < n; ++j) {
      a[j] = std::cos(-omega * j * kDt + psi);
      b[j] = std::cos(3 * (-omega * j * kDt + psi));
    }
    lin.push_back(a);
    third.push_back(b);
  }
  const auto pl = ba::separate_four_phase(lin[0], lin[1], lin[2], lin[3]);
  const auto pt = ba::separate_four_phase(third[0], third[1], third[2], third[3]);
  const std::vector<double> zero(n, 0.0);
  const bt::ArrayTolerance tol{0.0, 1e-12, 0.0};
  EXPECT_TRUE(bt::ArraysClose(pl.h1, lin[0], tol));
  EXPECT_TRUE(bt::ArraysClose(pl.h3, zero, tol));
  EXPECT_TRUE(bt::ArraysClose(pt.h3, third[0], tol));
  EXPECT_TRUE(bt::ArraysClose(pt.h1, zero, tol));
}

TEST(Separation, LinearAndSwapProperties) {
  const auto g = periodic_group();
  const auto a0 =
      bat::weakly_nonlinear(bat::analytic_record(g, 0.0, kN, kDt), kMean, kAlpha, kBeta);
  const auto a1 =
      bat::weakly_nonlinear(bat::analytic_record(g, 180.0, kN, kDt), kMean, kAlpha, kBeta);
  auto g2 = g;
  g2.focus_time = 40.0;
  const auto b0 =
      bat::weakly_nonlinear(bat::analytic_record(g2, 0.0, kN, kDt), 0.0, -kAlpha, kBeta);
  const auto b1 =
      bat::weakly_nonlinear(bat::analytic_record(g2, 180.0, kN, kDt), 0.0, -kAlpha, kBeta);
  const double p = 1.7, q = -0.4;
  std::vector<double> c0(kN), c1(kN);
  for (std::size_t j = 0; j < kN; ++j) {
    c0[j] = p * a0[j] + q * b0[j];
    c1[j] = p * a1[j] + q * b1[j];
  }
  const auto filter = ba::resolve_split_filter({}, 0.5);
  const auto pa = ba::separate_two_phase(a0, a1, kDt, filter);
  const auto pb = ba::separate_two_phase(b0, b1, kDt, filter);
  const auto pc = ba::separate_two_phase(c0, c1, kDt, filter);
  auto combine = [&](const std::vector<double>& u, const std::vector<double>& v) {
    std::vector<double> w(kN);
    for (std::size_t j = 0; j < kN; ++j) w[j] = p * u[j] + q * v[j];
    return w;
  };
  const bt::ArrayTolerance tol{0.0, 0.0, kRoundOffOfRange};
  EXPECT_TRUE(bt::ArraysClose(pc.odd, combine(pa.odd, pb.odd), tol));
  EXPECT_TRUE(bt::ArraysClose(pc.even, combine(pa.even, pb.even), tol));
  EXPECT_TRUE(bt::ArraysClose(pc.even_sub, combine(pa.even_sub, pb.even_sub), tol));
  EXPECT_TRUE(bt::ArraysClose(pc.even_super, combine(pa.even_super, pb.even_super), tol));

  const auto swapped = ba::separate_two_phase(a1, a0, kDt, filter);
  for (std::size_t j = 0; j < kN; ++j) {
    EXPECT_EQ(swapped.odd[j], -pa.odd[j]);
    EXPECT_EQ(swapped.even[j], pa.even[j]);
    EXPECT_EQ(swapped.even_sub[j], pa.even_sub[j]);
  }
}
