// NewWave focused groups, directional spreading and regular waves.
// Sources and tolerances:
//  - NewWave (Tromans et al. 1991) / docs/waves.md: all crests meet at (x0, y0, t0), so
//    the linear elevation there is sum a_n = A: round-off (1e-12 relative).
//  - Phase shift psi = 180 deg negates every component: the linear fields of a crest/trough
//    pair sum to zero to round-off (1e-13 of A).
//  - The frequencies lie on the grid i df (the uniform-grid contract): exact integers to 1e-9.
//  - Wrapped-normal weights sum to 1 and have standard deviation sigma_theta within the
//    truncation and discretisation error of a 3-sigma, 21-point grid (2 %).
#include "engine/waves/focused_group.hpp"

#include <cmath>
#include <numbers>

#include "engine/waves/dispersion.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;

namespace {

bw::FocusedGroupParams f14(double psi, double spread, int n_dir) {
  bw::FocusedGroupParams p;
  p.hs = 0.218;
  p.tp = 2.245;
  p.focus_amplitude = 0.245;
  p.focus_x = 7.73;
  p.focus_y = 15.0;
  p.focus_time = 30.0;
  p.phase_shift_deg = psi;
  p.spreading_deg = spread;
  p.n_directions = n_dir;
  p.f_min_hz = 0.25;
  p.f_max_hz = 1.5;
  p.n_frequencies = 161;
  return p;
}

double linear_eta(const std::vector<bw::LinearComponent>& comps, double x, double y, double t) {
  double s = 0.0;
  for (const auto& c : comps) {
    s += c.amplitude * std::cos(c.k * (x * std::cos(c.direction) + y * std::sin(c.direction)) -
                                c.omega * t + c.phase);
  }
  return s;
}

}  // namespace

TEST(FocusedGroup, SumsToTheFocusAmplitudeAtTheFocus) {
  const bw::Basin basin;
  for (double spread : {0.0, 20.0}) {
    const auto p = f14(0.0, spread, spread > 0 ? 21 : 1);
    const auto comps = bw::focused_group_components(p, basin);
    EXPECT_EQ(comps.size(), static_cast<std::size_t>(161 * p.n_directions));
    EXPECT_CLOSE(linear_eta(comps, p.focus_x, p.focus_y, p.focus_time), p.focus_amplitude, 1e-12,
                 0.0);
    // Anywhere else and at other times the crests do not all meet.
    EXPECT_LT(linear_eta(comps, p.focus_x, p.focus_y, p.focus_time + 3.0), 0.5 * p.focus_amplitude);
    double total = 0.0;
    for (const auto& c : comps) total += c.amplitude;
    EXPECT_CLOSE(total, p.focus_amplitude, 1e-12, 0.0);
  }
}

TEST(FocusedGroup, PhaseShift180NegatesTheLinearField) {
  const bw::Basin basin;
  const auto crest = bw::focused_group_components(f14(0.0, 20.0, 11), basin);
  const auto trough = bw::focused_group_components(f14(180.0, 20.0, 11), basin);
  for (double t : {0.0, 12.3, 29.0, 30.0, 41.7}) {
    for (auto [x, y] : {std::pair{6.98, 18.8}, {7.73, 15.0}, {1.74, 14.99}}) {
      const double a = linear_eta(crest, x, y, t), b = linear_eta(trough, x, y, t);
      EXPECT_NEAR(a + b, 0.0, 1e-13 * 0.245) << t << " " << x;
    }
  }
}

TEST(FocusedGroup, FrequenciesLieOnAUniformGrid) {
  const auto p = f14(0.0, 0.0, 1);
  const auto comps = bw::focused_group_components(p, bw::Basin{});
  const double df = p.frequency_step_hz();
  EXPECT_CLOSE(df, 1.25 / 160.0, 1e-15, 0.0);
  EXPECT_CLOSE(p.repeat_period(), 128.0, 1e-12, 0.0);
  for (const auto& c : comps) {
    const double bin = c.omega / (2.0 * std::numbers::pi * df);
    EXPECT_NEAR(bin, std::round(bin), 1e-9);
    EXPECT_CLOSE(c.omega * c.omega, bw::kGravity * c.k * std::tanh(c.k * 3.0), 1e-13, 0.0);
  }
}

TEST(FocusedGroup, WrappedNormalWeights) {
  std::vector<double> dirs;
  const auto w = bw::wrapped_normal_weights(0.0, 20.0, 21, &dirs);
  double sum = 0.0, var = 0.0;
  for (std::size_t j = 0; j < w.size(); ++j) {
    sum += w[j];
    var += w[j] * dirs[j] * dirs[j];
  }
  EXPECT_CLOSE(sum, 1.0, 1e-14, 0.0);
  EXPECT_CLOSE(std::sqrt(var) * 180.0 / std::numbers::pi, 20.0, 0.02, 0.0);
  EXPECT_CLOSE(dirs.front(), -60.0 * std::numbers::pi / 180.0, 1e-14, 0.0);
  const auto w0 = bw::wrapped_normal_weights(0.0, 0.0, 1, &dirs);
  EXPECT_EQ(w0.size(), 1u);
  EXPECT_EQ(w0[0], 1.0);
}

TEST(FocusedGroup, ValidationNamesTheField) {
  auto p = f14(0.0, 20.0, 1);  // spread with one direction
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("n_directions"), std::string::npos) << e.what();
  }
  p = f14(0.0, 0.0, 1);
  p.f_max_hz = 0.2;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = f14(0.0, 95.0, 21);
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("spreading_deg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("95"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(f14(0.0, 20.0, 21).validate());
}

TEST(RegularWave, CrestAtOriginAndHalfHeightAmplitude) {
  const auto comps = bw::regular_wave_components(0.218, 2.245, 0.0, 0.0, bw::Basin{});
  ASSERT_EQ(comps.size(), 1u);
  EXPECT_CLOSE(comps[0].amplitude, 0.109, 1e-15, 0.0);
  EXPECT_CLOSE(linear_eta(comps, 0.0, 0.0, 0.0), 0.109, 1e-15, 0.0);
  EXPECT_THROW(bw::regular_wave_components(0.2, -1.0, 0.0, 0.0, bw::Basin{}),
               std::invalid_argument);
}
