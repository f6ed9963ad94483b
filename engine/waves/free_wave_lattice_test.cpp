// The direction lattice of the spurious free waves (docs/waves.md, "Spurious free waves: the
// direction lattice"): the merged field against the exact one (every distinct (bin, K_y)
// wave kept, nothing dropped) at the paper's gauges for F14s.
// Sources and tolerances:
//  - The bound is the Lagrange interpolation remainder (equispaced nodes, central interval) with
//    the derivatives of e^{i K r cos(theta - alpha)} (times cos or sin theta) bounded by the
//    Touchard polynomial T_p(K R + 1), plus the sum of the truncated amplitudes. It bounds
//    sum over bins |exact_b - merged_b| (the per-bin complex amplitudes at a point), hence the
//    error at every time; it is checked as stated, with 1e-12 m for round-off.
//  - Velocities carry the factor g K / omega (and cos or sin theta, inside the bound) per bin.
#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <utility>
#include <vector>

#include "engine/waves/focused_group.hpp"
#include "engine/waves/pair_table.hpp"
#include "engine/waves/simd_kernels.hpp"
#include "engine/waves/wave_field.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;
namespace bd = basintwin::waves::detail;

namespace {

// Round-off of summing ~10^6 waves of amplitude < 1e-3 m.
constexpr double kRoundOff = 1e-12;  // [m]

struct Gauge {
  double x, y;
};
// Table 1 of the paper (WG5 has no position).
const std::vector<Gauge> kGauges{{5.58, 14.94}, {7.83, 13.56}, {7.83, 16.32}, {6.98, 12.8},
                                 {2.74, 15.01}, {2.24, 15.01}, {1.74, 14.99}, {6.98, 18.8},
                                 {6.9, 10.45},  {11.93, 15.04}};

std::vector<bw::LinearComponent> sorted_components(double spread, int n_dir) {
  bw::FocusedGroupParams p;  // F14: Hs 0.218, Tp 2.245, A 0.245
  p.hs = 0.218;
  p.tp = 2.245;
  p.focus_amplitude = 0.245;
  p.focus_x = 7.73;
  p.focus_y = 15.0;
  p.focus_time = 30.0;
  p.spreading_deg = spread;
  p.n_directions = n_dir;
  p.f_min_hz = 0.25;
  p.f_max_hz = 1.5;
  p.n_frequencies = 161;
  auto c = bw::focused_group_components(p, bw::Basin{});
  std::stable_sort(c.begin(), c.end(),
                   [](const auto& a, const auto& b) { return a.omega < b.omega; });
  return c;
}

// Per-bin complex amplitudes of a set of free waves at (x, y): elevation (weight 1) or the
// surface velocity along x (weight g K cos(theta) / omega).
std::map<long, std::complex<double>> bins_at(const std::vector<bw::LinearComponent>& waves,
                                             double df, double x, double y, bool velocity) {
  std::map<long, std::complex<double>> out;
  for (const auto& f : waves) {
    const double weight = velocity ? bw::kGravity * f.k * std::cos(f.direction) / f.omega : 1.0;
    out[std::lround(f.omega / (2.0 * std::numbers::pi * df))] +=
        weight * std::polar(f.amplitude, f.phase + f.k * (x * std::cos(f.direction) +
                                                          y * std::sin(f.direction)));
  }
  return out;
}

double bin_distance(const std::map<long, std::complex<double>>& a,
                    std::map<long, std::complex<double>> b) {
  double s = 0.0;
  for (const auto& [bin, v] : a) {
    s += std::abs(v - b[bin]);
    b.erase(bin);
  }
  for (const auto& [bin, v] : b) s += std::abs(v);
  return s;
}

struct Merged {
  std::vector<bw::LinearComponent> exact, lattice;
  bd::FreeWaveStats exact_stats, stats;
  double df = 0.0;
};

Merged merge_both(double spread, int n_dir) {
  const bw::Basin basin;
  const auto comps = sorted_components(spread, n_dir);
  const bd::FrequencyGrid grid = bd::frequency_grid(comps);
  const bd::PairTable table(comps, grid.bins, basin.depth, bw::kGravity);
  Merged m;
  m.df = grid.df_hz;
  m.exact = bd::spurious_free_waves(comps, grid, table, basin, bw::kGravity,
                                    bd::FreeWaveMerge::kExact, &m.exact_stats);
  m.lattice = bd::spurious_free_waves(comps, grid, table, basin, bw::kGravity,
                                      bd::FreeWaveMerge::kLattice, &m.stats);
  return m;
}

}  // namespace

TEST(FreeWaveLattice, SpacingShrinksWithTheRegionAndTheWaveNumber) {
  EXPECT_GT(bd::lattice_spacing(1.0, 10.0), bd::lattice_spacing(2.0, 10.0));
  EXPECT_GT(bd::lattice_spacing(1.0, 10.0), bd::lattice_spacing(1.0, 20.0));
  // Large K R: spacing ~ c / (K R); the phase step between nodes at the rim stays below 1 rad.
  const double kr = 1000.0;
  EXPECT_LT(bd::lattice_spacing(kr / 18.0, 18.0) * kr, 1.0);
  EXPECT_GT(bd::lattice_spacing(kr / 18.0, 18.0) * kr, 0.1);
}

TEST(FreeWaveLattice, F14sMergedFieldMatchesTheExactOneWithinTheBoundAtTheGauges) {
  const Merged m = merge_both(20.0, 15);
  // The lattice is what makes the spread case cheap: 30x fewer waves than the exact merge.
  EXPECT_GT(m.exact.size(), 30 * m.lattice.size());
  EXPECT_GT(m.stats.lattice_waves, m.stats.pair_waves * 9 / 10);
  EXPECT_EQ(m.stats.pair_waves, m.exact_stats.pair_waves);
  EXPECT_EQ(m.exact_stats.truncation_bound, 0.0);
  const double bound = m.stats.interpolation_bound + m.stats.truncation_bound;
  // The bound is small against the free waves themselves (their amplitude sum, ~ the peak of
  // the free packet for a focused group): 0.1 % truncation plus the 1e-5 lattice tolerance.
  EXPECT_LT(bound, 1.1e-3 * m.stats.pair_amplitude_sum);
  EXPECT_LE(m.stats.interpolation_bound, bd::kLatticeTolerance * m.stats.pair_amplitude_sum);
  EXPECT_GT(m.stats.interpolation_bound, 0.0);
  double worst = 0.0, worst_u = 0.0, scale = 0.0;
  double max_gk_over_omega = 0.0;
  for (const auto& f : m.exact) {
    max_gk_over_omega = std::max(max_gk_over_omega, bw::kGravity * f.k / f.omega);
  }
  for (const auto& g : kGauges) {
    const auto exact = bins_at(m.exact, m.df, g.x, g.y, false);
    const double err = bin_distance(exact, bins_at(m.lattice, m.df, g.x, g.y, false));
    EXPECT_LE(err, bound + kRoundOff) << "gauge at " << g.x << ", " << g.y;
    worst = std::max(worst, err);
    for (const auto& [bin, v] : exact) scale = std::max(scale, std::abs(v));
    const double err_u = bin_distance(bins_at(m.exact, m.df, g.x, g.y, true),
                                      bins_at(m.lattice, m.df, g.x, g.y, true));
    EXPECT_LE(err_u, max_gk_over_omega * bound + kRoundOff);
    worst_u = std::max(worst_u, err_u);
  }
  // Not vacuous: the merged field does differ from the exact one.
  EXPECT_GT(worst, 0.0);
  std::printf(
      "F14s free waves: %zu exact, %zu merged; bound %.3g m (lattice %.3g, truncation %.3g), "
      "worst sum_b |error| at a gauge %.3g m (eta), %.3g m/s (u); amplitude sum %.4g m\n",
      m.exact.size(), m.lattice.size(), bound, m.stats.interpolation_bound,
      m.stats.truncation_bound, worst, worst_u, m.stats.pair_amplitude_sum);
  // The field uses the lattice waves.
  const bw::WaveField field(sorted_components(20.0, 15), bw::Basin{});
  ASSERT_EQ(field.free_waves().size(), m.lattice.size());
  EXPECT_EQ(field.free_waves().front().amplitude, m.lattice.front().amplitude);
}

TEST(FreeWaveLattice, UnidirectionalWavesSitOnTheNodesExactly) {
  // All pair waves of a unidirectional sea have theta = 0, a node: the lattice is exact, and
  // only the bounded truncation differs.
  const Merged m = merge_both(0.0, 1);
  EXPECT_EQ(m.stats.lattice_waves, m.stats.pair_waves);
  for (const auto& g : kGauges) {
    const double err = bin_distance(bins_at(m.exact, m.df, g.x, g.y, false),
                                    bins_at(m.lattice, m.df, g.x, g.y, false));
    EXPECT_LE(err, m.stats.truncation_bound + kRoundOff);
  }
}

TEST(FreeWaveLattice, VectorPairsGiveTheScalarLoopsWavesToRoundOff) {
  // detail::free_wave_pairs (simd_kernels.hpp) forms the pair waves with the scalar loop's
  // operations in its order, and the waves of a bin reach its lattice in the same order; only
  // theta comes from xsimd's atan2 (measured within 3 units in the last place of libm's),
  // with libm's where t = theta / spacing is within 1e-9 of a node, so that every stencil is
  // the scalar loop's. Source: the scalar loop itself, run under ScalarKernelsScope. Exact:
  // the counts, the bins, wave numbers and directions. Round-off: a stencil coordinate u moves
  // by at most 3 ulp(theta) / spacing, which moves a Lagrange weight by at
  // most max |L_i'| (below 10 on the central interval of 10 nodes) times that: each lattice
  // wave within that bound times the amplitude sum of the pair waves (the bound printed; the
  // measured difference is far below it). Spread F14s and a long-crested sea.
  if (!bd::cpu_has_simd_kernels()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  for (const auto& [spread, n_dir] : {std::pair{20.0, 15}, std::pair{0.0, 1}}) {
    const bw::Basin basin;
    const auto comps = sorted_components(spread, n_dir);
    const bd::FrequencyGrid grid = bd::frequency_grid(comps);
    const bd::PairTable table(comps, grid.bins, basin.depth, bw::kGravity);
    bd::FreeWaveStats vs, ss;
    const auto vector_waves = bd::spurious_free_waves(comps, grid, table, basin, bw::kGravity,
                                                      bd::FreeWaveMerge::kLattice, &vs);
    std::vector<bw::LinearComponent> scalar_waves;
    {
      const bd::ScalarKernelsScope scalar;
      scalar_waves = bd::spurious_free_waves(comps, grid, table, basin, bw::kGravity,
                                             bd::FreeWaveMerge::kLattice, &ss);
    }
    ASSERT_EQ(vector_waves.size(), scalar_waves.size()) << "spread " << spread;
    ASSERT_GT(vector_waves.size(), 100u);
    double worst = 0.0;
    for (std::size_t i = 0; i < vector_waves.size(); ++i) {
      const auto& v = vector_waves[i];
      const auto& c = scalar_waves[i];
      EXPECT_EQ(v.omega, c.omega) << i;
      EXPECT_EQ(v.k, c.k) << i;
      EXPECT_EQ(v.direction, c.direction) << i;
      worst = std::max(
          worst, std::abs(std::polar(v.amplitude, v.phase) - std::polar(c.amplitude, c.phase)));
    }
    // The bound: 10 x 3 ulp(pi / 2) / (the smallest spacing, that of the largest free wave
    // number over the basin's radius) times the pair amplitude sum.
    double k_max = 0.0;
    for (const auto& c : scalar_waves) k_max = std::max(k_max, c.k);
    const double radius = 0.5 * std::hypot(basin.length, basin.width);
    const double ulp = std::nextafter(0.5 * std::numbers::pi, 4.0) - 0.5 * std::numbers::pi;
    const double bound = 10.0 * 3.0 * ulp / bd::lattice_spacing(k_max, radius);
    EXPECT_LE(worst, bound * ss.pair_amplitude_sum) << "spread " << spread;
    EXPECT_EQ(vs.pair_waves, ss.pair_waves);
    EXPECT_EQ(vs.lattice_waves, ss.lattice_waves);
    EXPECT_EQ(vs.pair_amplitude_sum, ss.pair_amplitude_sum);
    EXPECT_EQ(vs.interpolation_bound, ss.interpolation_bound);
    std::printf(
        "spread %.0f deg: %zu free waves, largest difference %.3g m (%.3g of the pair "
        "amplitude sum, bound %.3g)\n",
        spread, vector_waves.size(), worst, worst / ss.pair_amplitude_sum, bound);
  }
}
