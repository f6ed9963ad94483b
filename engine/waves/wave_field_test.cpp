// WaveField: crest/trough pairs, spurious free waves, kinematics.
// Sources and tolerances:
//  - Two-phase separation (Fitzgerald et al. 2014; docs/analysis.md): with second order,
//    (X0 + X180)/2 is the second-order field and (X0 - X180)/2 the linear one. The reference
//    second-order field is summed here pair by pair from bound_pair_kernel (independent of the
//    per-bin precomputation): 1e-9 of the range (round-off of ~10^4 pair terms and of the
//    rotating phasors). With second order off the even part is zero to round-off (1e-13 A).
//  - Spurious free superharmonics of a first-order flap: the packet leaves the paddle when the
//    group passes x = 0 (t0 - x0 / cg1) and travels at the group speed cg2 of the free second
//    harmonic: t = t0 - x0 / cg1 + x_WG9 / cg2 (docs/waves.md: the packet reaches
//    the floater about 5 s after the group). The packet's peak is found on the high-passed
//    even part; +-0.8 s allows for the dispersion of the packet over the band (its frequencies
//    1.5 fp..2.5 fp travel at 0.95..0.55 cg2 ... cg2 at 2 fp is used).
//  - Continuity (Laplace): central differences of the velocity, step 1e-3 m, truncation error
//    ~ (k dz)^2 / 6 of the largest term: |div u| < 1e-5 of |du/dx| + |dw/dz|.
//  - Linear free-surface conditions at z = 0 (first order): w = d eta / dt (central difference in
//    time, dt = 1e-4 s: 1e-6 relative), dynamic pressure = rho g eta (round-off of the
//    rotated phasors, 1e-10 relative).
#include "engine/waves/wave_field.hpp"

#include <Eigen/Geometry>
#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "engine/waves/dispersion.hpp"
#include "engine/waves/focused_group.hpp"
#include "engine/waves/second_order.hpp"
#include "engine/waves/simd_kernels.hpp"
#include "engine/waves/sincos.hpp"
#include "engine/waves/wavemaker.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;
using basintwin::testing::ArraysClose;

namespace {

constexpr double kWg9X = 6.98, kWg9Y = 18.8;
// Superharmonic part of the even part: above 1.5 fp (between the sub- and superharmonic bands).
constexpr double kSuperCutoffOverFp = 1.5;

struct PaperCase {
  const char* name;
  double hs, tp, a;
};
constexpr PaperCase kF11{"F11", 0.165, 2.024, 0.196};
constexpr PaperCase kF14{"F14", 0.218, 2.245, 0.245};

bw::FocusedGroupParams group(const PaperCase& c, double psi, double spread = 0.0, int n_dir = 1,
                             int n_freq = 161) {
  bw::FocusedGroupParams p;
  p.hs = c.hs;
  p.tp = c.tp;
  p.focus_amplitude = c.a;
  p.focus_x = 7.73;
  p.focus_y = 15.0;
  p.focus_time = 30.0;
  p.phase_shift_deg = psi;
  p.spreading_deg = spread;
  p.n_directions = n_dir;
  p.f_min_hz = 0.25;
  p.f_max_hz = 1.5;
  p.n_frequencies = n_freq;
  return p;
}

bw::WaveModelOptions options(bw::Generation g, bool second = true,
                             bw::Stretching s = bw::Stretching::kWheeler) {
  bw::WaveModelOptions o;
  o.generation = g;
  o.second_order = second;
  o.stretching = s;
  return o;
}

// Brute-force second-order elevation: every unordered pair from the public kernel.
double brute_force_eta2(const std::vector<bw::LinearComponent>& comps, double x, double y, double t,
                        double depth) {
  double s = 0.0;
  for (std::size_t m = 0; m < comps.size(); ++m) {
    for (std::size_t n = 0; n <= m; ++n) {
      const auto& hi = comps[m].omega >= comps[n].omega ? comps[m] : comps[n];
      const auto& lo = comps[m].omega >= comps[n].omega ? comps[n] : comps[m];
      const auto kern = bw::bound_pair_kernel(hi.omega, hi.k, hi.direction, lo.omega, lo.k,
                                              lo.direction, depth, n == m);
      auto psi = [&](const bw::LinearComponent& c) {
        return c.k * (x * std::cos(c.direction) + y * std::sin(c.direction)) - c.omega * t +
               c.phase;
      };
      const std::complex<double> zs = std::polar(hi.amplitude * lo.amplitude, psi(hi) + psi(lo));
      const std::complex<double> zd = std::polar(hi.amplitude * lo.amplitude, psi(hi) - psi(lo));
      s += (kern.sum.eta * zs).real();
      if (n != m) s += (kern.difference.eta * zd).real();
    }
  }
  return s;
}

std::vector<double> even_part(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> e(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) e[i] = 0.5 * (a[i] + b[i]);
  return e;
}

// Zero-phase high pass by FFT of a periodic record (the group repeats every 1/df, and the
// record spans exactly one repeat period, so there is no leakage).
std::vector<double> high_pass(const std::vector<double>& x, double dt, double f_cut) {
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spec;
  fft.fwd(spec, x);
  const double df = 1.0 / (dt * static_cast<double>(x.size()));
  for (std::size_t j = 0; j < spec.size(); ++j) {
    const double f = df * static_cast<double>(std::min(j, spec.size() - j));
    if (f < f_cut) spec[j] = 0.0;
  }
  std::vector<double> out;
  fft.inv(out, spec);
  return out;
}

// Time and value of max |x| for t in [t_lo, t_hi].
std::pair<double, double> peak_in(const std::vector<double>& x, double dt, double t_lo,
                                  double t_hi) {
  double best = -1.0, t_best = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double t = i * dt;
    if (t < t_lo || t > t_hi) continue;
    if (std::abs(x[i]) > best) {
      best = std::abs(x[i]);
      t_best = t;
    }
  }
  return {t_best, best};
}

}  // namespace

TEST(WaveField, IdealPairEvenPartIsTheBoundSecondOrderField) {
  const bw::Basin basin;
  const auto c0 = bw::focused_group_components(group(kF11, 0.0), basin);
  const auto c180 = bw::focused_group_components(group(kF11, 180.0), basin);
  const bw::WaveField w0(c0, basin, options(bw::Generation::kIdeal));
  const bw::WaveField w180(c180, basin, options(bw::Generation::kIdeal));
  const double dt = 0.5, t0 = 20.0;
  const std::size_t n = 40;
  const auto x0 = w0.elevation_series(kWg9X, kWg9Y, t0, dt, n);
  const auto x180 = w180.elevation_series(kWg9X, kWg9Y, t0, dt, n);
  std::vector<double> even = even_part(x0, x180), odd(n), bound(n), linear(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = t0 + i * dt;
    odd[i] = 0.5 * (x0[i] - x180[i]);
    bound[i] = brute_force_eta2(c0, kWg9X, kWg9Y, t, basin.depth);
    linear[i] = w0.linear_elevation(kWg9X, kWg9Y, t);
  }
  EXPECT_TRUE(ArraysClose(even, bound, {0.0, 0.0, 1e-9}));
  EXPECT_TRUE(ArraysClose(odd, linear, {0.0, 0.0, 1e-9}));
  // The bound field is a real second-order field: crest-focused, its peak is a few percent of A.
  const double peak = *std::max_element(bound.begin(), bound.end());
  EXPECT_GT(peak, 0.02 * kF11.a);
  EXPECT_LT(peak, 0.3 * kF11.a);
  // elevation() at a single time agrees with the series.
  EXPECT_NEAR(w0.elevation(kWg9X, kWg9Y, t0 + 10 * dt), x0[10], 1e-12);
}

TEST(WaveField, WithoutSecondOrderTheEvenPartIsZero) {
  const bw::Basin basin;
  for (auto gen : {bw::Generation::kIdeal, bw::Generation::kFlap}) {
    const bw::WaveField w0(bw::focused_group_components(group(kF14, 0.0, 20.0, 7), basin), basin,
                           options(gen, false));
    const bw::WaveField w180(bw::focused_group_components(group(kF14, 180.0, 20.0, 7), basin),
                             basin, options(gen, false));
    const auto x0 = w0.elevation_series(kWg9X, kWg9Y, 0.0, 0.05, 1200);
    const auto x180 = w180.elevation_series(kWg9X, kWg9Y, 0.0, 0.05, 1200);
    double worst = 0.0;
    for (std::size_t i = 0; i < x0.size(); ++i) worst = std::max(worst, std::abs(x0[i] + x180[i]));
    EXPECT_LT(worst, 1e-13 * kF14.a);
    EXPECT_TRUE(w0.free_waves().empty());
  }
}

// The spurious superharmonic packet of a first-order flap at WG9 (docs/waves.md).
class SpuriousPacket : public ::testing::TestWithParam<PaperCase> {};

TEST_P(SpuriousPacket, ArrivesAfterTheGroupInFlapAndIsGoneInFlap2) {
  const PaperCase c = GetParam();
  const bw::Basin basin;
  const double dt = 0.05;
  const std::size_t n = 2560;  // 128 s = one repeat period
  auto even_super = [&](bw::Generation gen) {
    const bw::WaveField w0(bw::focused_group_components(group(c, 0.0), basin), basin, options(gen));
    const bw::WaveField w180(bw::focused_group_components(group(c, 180.0), basin), basin,
                             options(gen));
    const auto even = even_part(w0.elevation_series(kWg9X, kWg9Y, 0.0, dt, n),
                                w180.elevation_series(kWg9X, kWg9Y, 0.0, dt, n));
    return high_pass(even, dt, kSuperCutoffOverFp / c.tp);
  };
  const auto flap = even_super(bw::Generation::kFlap);
  const auto flap2 = even_super(bw::Generation::kFlap2);
  const auto ideal = even_super(bw::Generation::kIdeal);

  const double fp = 1.0 / c.tp;
  const double cg1 =
      bw::group_speed(bw::wave_number(2 * std::numbers::pi * fp, basin.depth), basin.depth);
  const double cg2 =
      bw::group_speed(bw::wave_number(4 * std::numbers::pi * fp, basin.depth), basin.depth);
  const double t_group = 30.0 - (7.73 - kWg9X) / cg1;
  const double t_free = 30.0 - 7.73 / cg1 + kWg9X / cg2;
  constexpr double kArrivalTol = 0.8;  // [s]

  const auto [t_bound, bound_peak] = peak_in(ideal, dt, 20.0, 45.0);
  EXPECT_NEAR(t_bound, t_group, kArrivalTol) << c.name;
  const auto [t_late, late_peak] = peak_in(flap, dt, t_group + 2.5, 50.0);
  EXPECT_NEAR(t_late, t_free, kArrivalTol) << c.name;
  EXPECT_GT(t_late - t_group, 3.5) << c.name;  // "about 5 s after the group"
  // Magnitude: the paper finds the spurious packet of the same order as the bound
  // superharmonics; require within a factor 3 either way.
  EXPECT_GT(late_peak, bound_peak / 3.0) << c.name;
  EXPECT_LT(late_peak, bound_peak * 3.0) << c.name;
  // flap2 is the ideal field (round-off: 1e-9 of the range), so around the free packet's
  // arrival only the tail of the bound superharmonics is left: below 30 % of the flap packet.
  EXPECT_TRUE(ArraysClose(flap2, ideal, {0.0, 0.0, 1e-9}));
  const auto [t2, late2] = peak_in(flap2, dt, t_free - 1.0, t_free + 1.0);
  EXPECT_LT(late2, 0.3 * late_peak) << c.name << " at " << t2;
  std::printf(
      "%s WG9: group %.2f s, bound super peak %.4f m; free packet %.2f s (expected "
      "%.2f s), peak %.4f m; cg1 %.3f cg2 %.3f m/s\n",
      c.name, t_bound, bound_peak, t_late, t_free, late_peak, cg1, cg2);
}

INSTANTIATE_TEST_SUITE_P(PaperCases, SpuriousPacket, ::testing::Values(kF11, kF14),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(WaveField, VelocityIsDivergenceFreeAndIrrotational) {
  const bw::Basin basin;
  auto p = group(kF14, 0.0, 20.0, 5, 16);
  p.f_min_hz = 0.3;
  p.f_max_hz = 1.05;
  for (auto gen : {bw::Generation::kIdeal, bw::Generation::kFlap}) {
    const bw::WaveField w(bw::focused_group_components(p, basin), basin,
                          options(gen, true, bw::Stretching::kNone));
    const double d = 1e-3;
    for (const Eigen::Vector3d& q :
         {Eigen::Vector3d(7.0, 15.5, -0.3), Eigen::Vector3d(5.0, 13.0, -1.2)}) {
      for (double t : {28.0, 30.0, 31.5}) {
        auto vel = [&](const Eigen::Vector3d& r) { return w.velocity(r, t); };
        Eigen::Matrix3d grad;  // grad(i, j) = d u_i / d x_j
        for (int j = 0; j < 3; ++j) {
          Eigen::Vector3d e = Eigen::Vector3d::Zero();
          e[j] = d;
          grad.col(j) = (vel(q + e) - vel(q - e)) / (2.0 * d);
        }
        const double scale = grad.cwiseAbs().sum();
        ASSERT_GT(scale, 1e-3);
        EXPECT_LT(std::abs(grad.trace()), 1e-5 * scale) << q.transpose() << " t " << t;
        EXPECT_LT(std::abs(grad(0, 2) - grad(2, 0)), 1e-5 * scale);  // irrotational
        EXPECT_LT(std::abs(grad(1, 2) - grad(2, 1)), 1e-5 * scale);
        EXPECT_LT(std::abs(grad(0, 1) - grad(1, 0)), 1e-5 * scale);
      }
    }
  }
}

TEST(WaveField, LinearFreeSurfaceConditions) {
  const bw::Basin basin;
  const bw::WaveField w(bw::focused_group_components(group(kF11, 0.0, 20.0, 5, 41), basin), basin,
                        options(bw::Generation::kIdeal, false, bw::Stretching::kVertical));
  const double rho = w.options().water_density, g = bw::kGravity, h = 1e-4;
  int checked = 0;
  for (double t = 25.0; t < 35.0; t += 0.37) {
    const double x = 7.0, y = 14.0;
    const double eta = w.elevation(x, y, t);
    if (eta < 1e-3) continue;  // z = 0 must be wet
    ++checked;
    const Eigen::Vector3d p(x, y, 0.0);
    const double deta_dt = (w.elevation(x, y, t + h) - w.elevation(x, y, t - h)) / (2.0 * h);
    EXPECT_CLOSE(w.velocity(p, t).z(), deta_dt, 1e-6, 1e-9);  // kinematic
    // dynamic; 1e-10: the pressure's phasors are rotated by recurrence, eta's summed directly
    EXPECT_CLOSE(w.dynamic_pressure(p, t), rho * g * eta, 1e-10, 1e-9);
    // Acceleration is the time derivative of the velocity.
    const Eigen::Vector3d du = (w.velocity(p, t + h) - w.velocity(p, t - h)) / (2.0 * h);
    EXPECT_LT((w.acceleration(p, t) - du).norm(), 1e-6 * du.norm() + 1e-9);
  }
  EXPECT_GT(checked, 5);
}

TEST(WaveField, FirstOrderKinematicsAreTheAiryComponentSums) {
  // The first-order sample (vector sincos, sums per frequency over the directions) against
  // linear (Airy) theory summed component by component with libm: for a component of
  // amplitude a, wave number k, frequency omega, direction theta and phase chi,
  //   eta = a cos chi, u_h = a omega cosh k(z+h) / sinh kh cos chi (cos theta, sin theta),
  //   w = a omega sinh k(z+h) / sinh kh sin chi, du_h/dt = a omega^2 ... sin chi (...),
  //   dw/dt = -a omega^2 sinh k(z+h) / sinh kh cos chi, p = rho g a cosh k(z+h) / cosh kh cos chi
  // (e.g. Dean and Dalrymple, Water Wave Mechanics, ch. 4). Spread F14 (7 directions x 81
  // frequencies), second order off. Tolerance: 1e-12 of the sum of the terms' magnitudes.
  const bw::Basin basin;
  const auto components = bw::focused_group_components(group(kF14, 0.0, 20.0, 7, 81), basin);
  const bw::WaveField w(components, basin,
                        options(bw::Generation::kIdeal, false, bw::Stretching::kVertical));
  const double h = basin.depth, g = w.options().gravity, rho = w.options().water_density;
  for (const Eigen::Vector3d& q :
       {Eigen::Vector3d(7.73, 15.0, -0.4), Eigen::Vector3d(3.0, 11.0, -2.5),
        Eigen::Vector3d(20.0, 19.0, -0.05)}) {
    for (const double t : {0.0, 29.1, 30.0, 57.3}) {
      double eta = 0.0, p = 0.0, eta_scale = 0.0, p_scale = 0.0;
      Eigen::Vector3d u = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
      double u_scale = 0.0, a_scale = 0.0;
      for (const auto& c : components) {
        const double chi = c.k * (q.x() * std::cos(c.direction) + q.y() * std::sin(c.direction)) -
                           c.omega * t + c.phase;
        const double ch = std::cosh(c.k * (q.z() + h)), sh = std::sinh(c.k * (q.z() + h));
        const double horizontal = c.amplitude * c.omega * ch / std::sinh(c.k * h);
        const double vertical = c.amplitude * c.omega * sh / std::sinh(c.k * h);
        const Eigen::Vector3d dir(std::cos(c.direction), std::sin(c.direction), 0.0);
        eta += c.amplitude * std::cos(chi);
        u += horizontal * std::cos(chi) * dir + Eigen::Vector3d(0, 0, vertical * std::sin(chi));
        a += c.omega *
             (horizontal * std::sin(chi) * dir - Eigen::Vector3d(0, 0, vertical * std::cos(chi)));
        p += rho * g * c.amplitude * ch / std::cosh(c.k * h) * std::cos(chi);
        eta_scale += c.amplitude;
        u_scale += horizontal + vertical;
        a_scale += c.omega * (horizontal + vertical);
        p_scale += rho * g * c.amplitude;
      }
      const auto s = w.sample(q, t);
      ASSERT_TRUE(s.wet);
      EXPECT_NEAR(s.elevation, eta, 1e-12 * eta_scale) << q.transpose() << " t " << t;
      EXPECT_LT((s.velocity - u).norm(), 1e-12 * u_scale) << q.transpose() << " t " << t;
      EXPECT_LT((s.acceleration - a).norm(), 1e-12 * a_scale) << q.transpose() << " t " << t;
      EXPECT_NEAR(s.dynamic_pressure, p, 1e-12 * p_scale) << q.transpose() << " t " << t;
    }
  }
}

TEST(WaveField, AnchorsReproduceTheExactSecondOrderKinematics) {
  const bw::Basin basin;
  const bw::WaveField exact(bw::focused_group_components(group(kF14, 0.0, 20.0, 5, 31), basin),
                            basin, options(bw::Generation::kFlap));
  bw::WaveField anchored(bw::focused_group_components(group(kF14, 0.0, 20.0, 5, 31), basin), basin,
                         options(bw::Generation::kFlap));
  const std::vector<Eigen::Vector3d> pts{{7.73, 15.0, -0.5}, {6.5, 15.0, -1.0}};
  anchored.prepare_points(pts);
  for (const auto& q : pts) {
    for (double t : {27.0, 30.0, 33.0}) {
      const auto a = anchored.sample(q, t), b = exact.sample(q, t);
      EXPECT_NEAR(a.elevation, b.elevation, 1e-12);
      EXPECT_LT((a.velocity - b.velocity).norm(), 1e-12);
      EXPECT_LT((a.acceleration - b.acceleration).norm(), 1e-11);
      EXPECT_NEAR(a.dynamic_pressure, b.dynamic_pressure, 1e-8);
    }
  }
  // Above the free surface everything is zero.
  const auto dry = exact.sample(Eigen::Vector3d(7.73, 15.0, 1.0), 30.0);
  EXPECT_FALSE(dry.wet);
  EXPECT_EQ(dry.velocity.norm(), 0.0);
}

TEST(WaveField, SimdKernelsAgreeWithTheScalarLoopsToRoundOff) {
  // simd_kernels.hpp: the kernels fuse multiplies and adds, factor per-frequency constants
  // out of the sums over directions, sum in lanes and take exponentials from xsimd (within an
  // ulp of libm): the samples differ from the scalar loops at round-off only, within 1e-13 of
  // the largest value of each quantity over the samples (the linear elevation within 1e-13 of
  // the sum of the amplitudes, its bound). Spread F14 (15 directions x 108 frequencies, the
  // catalogue's F14s grid), flap, second order, anchors (their pair sums by the kernels and by
  // the scalar loops) and points displaced from them, wet and dry, before, at and after the
  // focus, Wheeler and vertical stretching.
  if (!bw::detail::simd_kernels_available()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  const bw::Basin basin;
  const auto components = bw::focused_group_components(group(kF14, 0.0, 20.0, 15, 108), basin);
  const std::vector<Eigen::Vector3d> anchors{{7.73, 15.0, -0.3}, {7.0, 14.2, -0.05}};
  const std::vector<Eigen::Vector3d> points{
      Eigen::Vector3d(7.73, 15.0, -0.3), Eigen::Vector3d(7.75, 14.98, -0.28),
      Eigen::Vector3d(7.0, 14.2, 0.04), Eigen::Vector3d(3.0, 11.0, -2.5)};
  const std::vector<double> times{0.0, 12.345, 29.9, 30.0, 31.05, 59.995};
  double amplitude_sum = 0.0;  // the bound on the first-order elevation
  for (const auto& c : components) amplitude_sum += c.amplitude;
  for (const bw::Stretching stretching : {bw::Stretching::kWheeler, bw::Stretching::kVertical}) {
    bw::WaveField w(components, basin, options(bw::Generation::kFlap, true, stretching));
    w.prepare_points(anchors);
    // The same field with its anchors' pair sums from the scalar loops (the kernels'
    // detail::pair_sums_row against grid_pair_sums' own loop).
    bw::WaveField ws(components, basin, options(bw::Generation::kFlap, true, stretching));
    {
      const bw::detail::ScalarKernelsScope scalar;
      ws.prepare_points(anchors);
    }
    const bw::WaveField linear(components, basin,
                               options(bw::Generation::kFlap, false, stretching));
    // Without the coefficient table (as a sea whose table would pass 64 MB): the same rows
    // written per frequency as each point needs them, the same samples bit for bit.
    std::unique_ptr<bw::WaveField> rows;
    {
      const bw::detail::NoPairCoefTableScope no_table;
      rows = std::make_unique<bw::WaveField>(components, basin,
                                             options(bw::Generation::kFlap, true, stretching));
    }
    rows->prepare_points(anchors);
    for (const auto& q : points) {
      for (const double t : {12.345, 30.0}) {
        const auto a = w.sample(q, t), b = rows->sample(q, t);
        EXPECT_EQ(a.elevation, b.elevation);
        EXPECT_EQ(a.velocity, b.velocity);
        EXPECT_EQ(a.acceleration, b.acceleration);
        EXPECT_EQ(a.dynamic_pressure, b.dynamic_pressure);
      }
    }
    std::vector<bw::KinematicsSample> fast, slow;
    for (const auto& q : points) {
      for (const double t : times) {
        fast.push_back(w.sample(q, t));
        const bw::KinematicsSample linear_fast = linear.sample(q, t);
        const bw::detail::ScalarKernelsScope scalar;
        ASSERT_FALSE(bw::detail::simd_kernels_available());
        slow.push_back(ws.sample(q, t));
        EXPECT_NEAR(linear_fast.elevation, linear.sample(q, t).elevation, 1e-13 * amplitude_sum);
      }
    }
    double scale[8] = {};  // eta, u (3), a (3), p: the largest magnitudes
    auto values = [](const bw::KinematicsSample& k) {
      return std::array<double, 8>{k.elevation,        k.velocity.x(),     k.velocity.y(),
                                   k.velocity.z(),     k.acceleration.x(), k.acceleration.y(),
                                   k.acceleration.z(), k.dynamic_pressure};
    };
    for (const auto& k : slow) {
      const auto v = values(k);
      for (int i = 0; i < 8; ++i) scale[i] = std::max(scale[i], std::abs(v[i]));
    }
    int wet = 0;
    for (std::size_t n = 0; n < fast.size(); ++n) {
      EXPECT_EQ(fast[n].wet, slow[n].wet);
      wet += slow[n].wet ? 1 : 0;
      const auto a = values(fast[n]), b = values(slow[n]);
      for (int i = 0; i < 8; ++i) {
        EXPECT_LE(std::abs(a[i] - b[i]), 1e-13 * scale[i]) << "sample " << n << " quantity " << i;
      }
    }
    EXPECT_GT(wet, 12);         // most samples are wet: the kinematics were compared
    EXPECT_GT(scale[1], 0.01);  // and they are not small (m/s)
  }
  // The gauge series (rotating phasors in lanes, re-anchored every 1024 samples as the scalar
  // loop): 60 s at 200 Hz at WG9, within 1e-13 of the largest elevation.
  const bw::WaveField w(components, basin, options(bw::Generation::kFlap));
  const auto fast = w.elevation_series(kWg9X, kWg9Y, 0.0, 0.005, 12001);
  std::vector<double> slow;
  {
    const bw::detail::ScalarKernelsScope scalar;
    slow = w.elevation_series(kWg9X, kWg9Y, 0.0, 0.005, 12001);
  }
  double largest = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < slow.size(); ++i) {
    largest = std::max(largest, std::abs(slow[i]));
    worst = std::max(worst, std::abs(fast[i] - slow[i]));
  }
  EXPECT_GT(largest, 0.05);
  EXPECT_LE(worst, 1e-13 * largest);
  std::printf("gauge series: largest difference %.3g of the largest elevation\n", worst / largest);
  // The vector sincos: the same bits as the scalar dispatch would give on this CPU, element by
  // element whatever the array length (tails) and for the libm lanes beyond the limit.
  std::vector<double> x{0.1, -2.0, 1e3, 3e9, 0.785398163397448, -1e10, 7.0};
  std::vector<double> s1(x.size()), c1(x.size());
  bw::detail::sincos_array(x, s1, c1);
  for (std::size_t i = 0; i < x.size(); ++i) {
    double s2 = 0.0, c2 = 0.0;
    bw::detail::sincos_array(std::span<const double>(&x[i], 1), std::span<double>(&s2, 1),
                             std::span<double>(&c2, 1));
    EXPECT_EQ(s1[i], s2) << x[i];
    EXPECT_EQ(c1[i], c2) << x[i];
  }
}

TEST(WaveField, TrackedPointsAgreeWithSampleWithinTheirBound) {
  // sample_tracked (wave_field.hpp, docs/waves.md "Tracked points") carries each point's
  // first-order phasors from call to call, rotated by a degree 8/9 polynomial of
  // e^{i k.dx} (|k.dx| <= 0.1 rad, truncation below 2.8e-17) and re-evaluated exactly every
  // kTrackResync (32) calls: per component a relative error of at most 32 rotations of a few
  // units in the last place (about 32 x 4.4e-16 = 1.4e-14), so the samples stay within 1e-13
  // of the largest value of each quantity of sample()'s (the kernel test's bound). Spread F14
  // (15 x 108), flap, second order, anchors; three points moving on the 25 ms grid of a
  // floater's kinematics (surge, sway, heave oscillations of 5 cm and a slow drift), with
  // jumps of 0.3 m (k dx up to 2 rad: the polynomial would be wrong by 1e-3 there, so the
  // exact re-evaluation must take them) and repeated positions (no rotation).
  if (!bw::detail::simd_kernels_available()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  const bw::Basin basin;
  const auto components = bw::focused_group_components(group(kF14, 0.0, 20.0, 15, 108), basin);
  bw::WaveField w(components, basin, options(bw::Generation::kFlap));
  const std::vector<Eigen::Vector3d> base{
      {7.73, 15.0, -0.3}, {7.3, 14.6, -0.05}, {8.1, 15.4, -0.6}};
  w.prepare_points(base);
  const auto track = w.track(base.size());
  ASSERT_NE(track, nullptr);
  std::vector<bw::KinematicsSample> tracked(base.size());
  std::vector<std::array<double, 8>> a, b;
  auto values = [](const bw::KinematicsSample& k) {
    return std::array<double, 8>{k.elevation,        k.velocity.x(),     k.velocity.y(),
                                 k.velocity.z(),     k.acceleration.x(), k.acceleration.y(),
                                 k.acceleration.z(), k.dynamic_pressure};
  };
  std::vector<Eigen::Vector3d> pts(base.size());
  for (int j = 0; j < 800; ++j) {
    const double t = 22.0 + 0.025 * j;
    for (std::size_t i = 0; i < base.size(); ++i) {
      const double ph = 0.7 * static_cast<double>(i);
      pts[i] = base[i] + Eigen::Vector3d(0.05 * std::sin(2.8 * t + ph) + 0.002 * t,
                                         0.05 * std::cos(3.1 * t + ph), 0.03 * std::sin(2.5 * t));
      if (j % 97 == 50) pts[i].x() += 0.3;  // a jump: exact re-evaluation
    }
    const int repeats = j % 50 == 0 ? 2 : 1;  // the same positions twice (no rotation)
    for (int r = 0; r < repeats; ++r) {
      w.sample_tracked(pts, t, track.get(), tracked);
      for (std::size_t i = 0; i < base.size(); ++i) {
        a.push_back(values(tracked[i]));
        b.push_back(values(w.sample(pts[i], t)));
      }
    }
  }
  double scale[8] = {}, worst[8] = {};
  for (const auto& v : b) {
    for (int q = 0; q < 8; ++q) scale[q] = std::max(scale[q], std::abs(v[q]));
  }
  for (std::size_t n = 0; n < a.size(); ++n) {
    for (int q = 0; q < 8; ++q) worst[q] = std::max(worst[q], std::abs(a[n][q] - b[n][q]));
  }
  double worst_rel = 0.0;
  for (int q = 0; q < 8; ++q) {
    EXPECT_GT(scale[q], 0.0) << "quantity " << q;
    EXPECT_LE(worst[q], 1e-13 * scale[q]) << "quantity " << q;
    worst_rel = std::max(worst_rel, worst[q] / scale[q]);
  }
  EXPECT_GT(scale[1], 0.01);  // the kinematics are not small (m/s)
  std::printf("tracked points: largest difference %.3g of the quantity's largest value\n",
              worst_rel);
  // Without a track sample_tracked is sample(), bit for bit.
  w.sample_tracked(pts, 30.0, nullptr, tracked);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(values(tracked[i]), values(w.sample(pts[i], 30.0)));
  }
  // A track of another size or of another field is refused.
  EXPECT_THROW(
      w.sample_tracked(std::span(pts).first(2), 30.0, track.get(), std::span(tracked).first(2)),
      std::invalid_argument);
  const bw::WaveField other(components, basin, options(bw::Generation::kFlap));
  EXPECT_THROW(other.sample_tracked(pts, 30.0, track.get(), tracked), std::invalid_argument);
}

TEST(WaveField, PointsAlongALineAgreeWithSampleWithinTheTrackedBound) {
  // sample_tracked takes a point whose spacing from the point before continues a line's
  // (docs/waves.md, "Points along a line") from that point's phasors times the cell rotations
  // R = e^{i k.s} of the spacing s and the first-order correction 1 + i k.(s_i - s) of its
  // residual (below 1e-8 rad, the omitted term below 5e-17): per component a relative error of
  // a few units in the last place per point along the line (10 points: about 10 x 4.4e-16 on
  // top of the tracked head's 1.4e-14), so the samples stay within the tracked points' 1e-13 of
  // the largest value of each quantity of sample()'s. Spread F14, flap, second order; a member
  // of ten strips 0.25 m apart (rotations by sincos), a column of eight strips 0.1 m apart
  // tilted by the body's pitch (rotations by the polynomial), a lone point, a non-finite point
  // that breaks the line, and a line whose spacing changes by 1e-3 m from its fifth point (a
  // new rotation there); the body turns and moves on the 25 ms grid.
  if (!bw::detail::simd_kernels_available()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  const bw::Basin basin;
  const auto components = bw::focused_group_components(group(kF14, 0.0, 20.0, 15, 108), basin);
  bw::WaveField w(components, basin, options(bw::Generation::kFlap));
  const Eigen::Vector3d centre(7.73, 15.0, 0.0);
  std::vector<Eigen::Vector3d> body;  // body frame
  for (int m = 0; m < 10; ++m) body.emplace_back(-1.25 + 0.25 * m, 0.3 * (0.25 * m), -0.3);
  for (int m = 0; m < 8; ++m) body.emplace_back(1.5, -0.5, -0.45 + 0.1 * m);
  body.emplace_back(0.2, 0.9, -0.2);
  body.emplace_back(0.0, 0.0, 0.0);  // made non-finite below
  for (int m = 0; m < 9; ++m) body.emplace_back(-1.0, 1.0 + 0.2 * m + (m >= 5 ? 1e-3 : 0.0), -0.1);
  const std::size_t broken = 19;
  std::vector<Eigen::Vector3d> anchors;
  for (const auto& q : body) anchors.push_back(centre + q);
  anchors.erase(anchors.begin() + broken);
  w.prepare_points(anchors);
  const auto track = w.track(body.size());
  ASSERT_NE(track, nullptr);
  std::vector<bw::KinematicsSample> tracked(body.size());
  auto values = [](const bw::KinematicsSample& k) {
    return std::array<double, 8>{k.elevation,        k.velocity.x(),     k.velocity.y(),
                                 k.velocity.z(),     k.acceleration.x(), k.acceleration.y(),
                                 k.acceleration.z(), k.dynamic_pressure};
  };
  double scale[8] = {}, worst[8] = {};
  std::vector<Eigen::Vector3d> pts(body.size());
  for (int j = 0; j < 300; ++j) {
    const double t = 24.0 + 0.025 * j;
    const Eigen::Matrix3d rot =
        (Eigen::AngleAxisd(0.02 * std::sin(1.3 * t), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(0.03 * std::sin(1.1 * t), Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Eigen::Vector3d shift(0.05 * std::sin(2.8 * t) + 0.002 * t, 0.03 * std::cos(3.1 * t),
                                0.02 * std::sin(2.5 * t));
    for (std::size_t i = 0; i < body.size(); ++i) pts[i] = centre + shift + rot * body[i];
    pts[broken] = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
    w.sample_tracked(pts, t, track.get(), tracked);
    for (std::size_t i = 0; i < body.size(); ++i) {
      if (i == broken) continue;
      const auto a = values(tracked[i]);
      const auto b = values(w.sample(pts[i], t));
      for (int q = 0; q < 8; ++q) {
        scale[q] = std::max(scale[q], std::abs(b[q]));
        worst[q] = std::max(worst[q], std::abs(a[q] - b[q]));
      }
    }
  }
  double worst_rel = 0.0;
  for (int q = 0; q < 8; ++q) {
    EXPECT_GT(scale[q], 0.0) << "quantity " << q;
    EXPECT_LE(worst[q], 1e-13 * scale[q]) << "quantity " << q;
    worst_rel = std::max(worst_rel, worst[q] / scale[q]);
  }
  EXPECT_GT(scale[1], 0.01);
  std::printf("points along lines: largest difference %.3g of the quantity's largest value\n",
              worst_rel);
}

TEST(WaveField, WheelerStretchingAtTheCrestEqualsTheSurfaceValueOfLinearTheory) {
  // With Wheeler stretching, the velocity at z = eta is the linear surface velocity (z' = 0)
  // and the total pressure -rho g z + p_dyn vanishes there (first order only).
  const bw::Basin basin;
  const bw::WaveField w(bw::focused_group_components(group(kF11, 0.0), basin), basin,
                        options(bw::Generation::kIdeal, false, bw::Stretching::kWheeler));
  const bw::WaveField v(bw::focused_group_components(group(kF11, 0.0), basin), basin,
                        options(bw::Generation::kIdeal, false, bw::Stretching::kVertical));
  const double eta = w.elevation(7.73, 15.0, 30.0);
  EXPECT_CLOSE(eta, kF11.a, 1e-12, 0.0);
  const Eigen::Vector3d crest(7.73, 15.0, eta);
  EXPECT_LT((w.velocity(crest, 30.0) - v.velocity(Eigen::Vector3d(7.73, 15.0, 0.0), 30.0)).norm(),
            1e-12);
  EXPECT_CLOSE(w.dynamic_pressure(crest, 30.0), 1000.0 * bw::kGravity * eta, 1e-12, 0.0);
}

TEST(WaveField, PaddleStroke) {
  const bw::Basin basin;
  const auto reg = bw::regular_wave_components(0.1, 2.0, 0.0, 0.0, basin);
  const bw::WaveField ideal(reg, basin, options(bw::Generation::kIdeal));
  const auto zero = ideal.paddle_stroke_series(0.0, 0.01, 100);
  EXPECT_EQ(*std::max_element(zero.begin(), zero.end()), 0.0);
  const bw::WaveField flap(reg, basin, options(bw::Generation::kFlap, false));
  // Linear stroke: amplitude a / (H/S), leading the elevation at x = 0 by a quarter period:
  // X(t) = (a / TF) sin(omega t) while eta(0, t) = a cos(omega t).
  const double tf = bw::flap_transfer_function(reg[0].k, basin.depth, basin.hinge_height);
  const auto s = flap.paddle_stroke_series(0.0, 0.01, 400);
  for (std::size_t i = 0; i < s.size(); i += 37) {
    EXPECT_NEAR(s[i], 0.05 / tf * std::sin(reg[0].omega * i * 0.01), 1e-13);
  }
  // flap2 adds a second-order correction: the even part of a pair of strokes is non-zero.
  const auto reg180 = bw::regular_wave_components(0.1, 2.0, 0.0, 180.0, basin);
  const bw::WaveField f2(reg, basin, options(bw::Generation::kFlap2));
  const bw::WaveField f2i(reg180, basin, options(bw::Generation::kFlap2));
  const auto e =
      even_part(f2.paddle_stroke_series(0.0, 0.01, 400), f2i.paddle_stroke_series(0.0, 0.01, 400));
  EXPECT_GT(*std::max_element(e.begin(), e.end()), 1e-4 * 0.05 / tf);
}

TEST(WaveField, RejectsBadInputNamingTheField) {
  const bw::Basin basin;
  auto comps = bw::regular_wave_components(0.1, 2.0, 0.0, 0.0, basin);
  comps[0].k *= 1.01;
  try {
    bw::WaveField w(comps, basin);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("components[0].k"), std::string::npos) << e.what();
  }
  auto oblique = bw::regular_wave_components(0.1, 2.0, 0.0, 0.0, basin);
  oblique[0].direction = 2.0;
  EXPECT_THROW(bw::WaveField(oblique, basin, options(bw::Generation::kFlap)),
               std::invalid_argument);
  EXPECT_NO_THROW(bw::WaveField(oblique, basin, options(bw::Generation::kIdeal)));
  EXPECT_THROW(bw::parse_generation("flap3"), std::invalid_argument);
  EXPECT_EQ(bw::parse_stretching("wheeler"), bw::Stretching::kWheeler);
  EXPECT_EQ(bw::to_string(bw::Generation::kFlap2), "flap2");
}
