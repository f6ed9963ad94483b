// Components -> elevation record -> components (docs/drivers.md, "User wave components").
//
// Reference: the closed form of a sum of linear components in the engine's convention,
// eta(x, y, t) = sum a cos(k (x cos theta + y sin theta) - omega t + phi) (linear_component.hpp),
// evaluated in the test. For components on the record's own frequency grid j / (N dt) the
// discrete Fourier transform is exact, so the recovered amplitudes and phases agree to
// round-off: kRoundTrip bounds amplitudes (relative to the largest) and phases (radians).
#include "engine/waves/record_components.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/waves/basin.hpp"
#include "engine/waves/dispersion.hpp"
#include "engine/waves/wave_field.hpp"
#include "tests/testing/closeness.hpp"

namespace basintwin::waves {
namespace {

constexpr double kPi = std::numbers::pi;
// Round-off of an 800-point FFT of O(0.1 m) data, with margin: measured about 1e-15 m.
constexpr double kRoundTrip = 1e-11;

struct RecordSetup {
  double dt = 0.05;
  std::size_t n = 800;  // 40 s record
  double t0 = 5.0;      // run time of the first sample
  double x0 = 7.73, y0 = 15.0;
  double depth = 3.0;
  std::vector<int> bins;
  std::vector<LinearComponent> components;
};

RecordSetup make_setup(double direction_deg) {
  RecordSetup s;
  std::mt19937 rng(7);  // fixed seed: the test is deterministic
  std::uniform_real_distribution<double> amp(0.002, 0.03), ph(-kPi, kPi);
  const double length = s.dt * static_cast<double>(s.n);
  for (int j = 8; j <= 60; j += 4) {  // 0.2 .. 1.5 Hz
    LinearComponent c;
    c.omega = 2.0 * kPi * j / length;
    c.k = wave_number(c.omega, s.depth);
    c.amplitude = amp(rng);
    c.direction = direction_deg * kPi / 180.0;
    c.phase = ph(rng);
    s.bins.push_back(j);
    s.components.push_back(c);
  }
  return s;
}

double closed_form(const std::vector<LinearComponent>& cs, double x, double y, double t) {
  double eta = 0.0;
  for (const auto& c : cs) {
    eta += c.amplitude * std::cos(c.k * (x * std::cos(c.direction) + y * std::sin(c.direction)) -
                                  c.omega * t + c.phase);
  }
  return eta;
}

double wrapped(double a) { return std::remainder(a, 2.0 * kPi); }

void round_trip(double direction_deg) {
  const RecordSetup s = make_setup(direction_deg);
  std::vector<double> eta(s.n);
  for (std::size_t i = 0; i < s.n; ++i)
    eta[i] = closed_form(s.components, s.x0, s.y0, s.t0 + i * s.dt);

  RecordComponentsOptions o;
  o.x = s.x0;
  o.y = s.y0;
  o.direction_deg = direction_deg;
  o.start_time = s.t0;
  o.depth = s.depth;
  const std::vector<LinearComponent> got = components_from_record(eta, s.dt, o);
  ASSERT_EQ(got.size(), s.n / 2 - 1);  // every bin 0 < j < N/2
  double a_max = 0.0;
  for (const auto& c : s.components) a_max = std::max(a_max, c.amplitude);
  std::size_t next = 0;
  for (std::size_t j = 1; j < s.n / 2; ++j) {
    const LinearComponent& g = got[j - 1];
    EXPECT_CLOSE(g.omega, 2.0 * kPi * j / (s.n * s.dt), 1e-14, 0.0);
    EXPECT_CLOSE(g.k, wave_number(g.omega, s.depth), 1e-14, 0.0);
    EXPECT_NEAR(g.direction, direction_deg * kPi / 180.0, 1e-15);
    if (next < s.bins.size() && static_cast<int>(j) == s.bins[next]) {
      const LinearComponent& want = s.components[next];
      EXPECT_NEAR(g.amplitude, want.amplitude, kRoundTrip * a_max) << "bin " << j;
      EXPECT_NEAR(wrapped(g.phase - want.phase), 0.0, kRoundTrip / want.amplitude * a_max)
          << "bin " << j;
      ++next;
    } else {
      EXPECT_LT(g.amplitude, kRoundTrip * a_max) << "bin " << j << " should be empty";
    }
  }
  // The recovered components in the engine's wave field give the wave back between the
  // samples too (linear field, no paddle) and at another point down the basin.
  Basin basin;
  basin.depth = s.depth;
  WaveModelOptions wo;
  wo.second_order = false;
  wo.generation = Generation::kIdeal;
  const WaveField field(got, basin, wo);
  for (double t : {5.013, 17.3, 31.77}) {
    EXPECT_NEAR(field.linear_elevation(s.x0, s.y0, t), closed_form(s.components, s.x0, s.y0, t),
                50 * kRoundTrip * a_max);
    EXPECT_NEAR(field.linear_elevation(10.0, 12.0, t), closed_form(s.components, 10.0, 12.0, t),
                50 * kRoundTrip * a_max);
  }
}

TEST(RecordComponents, RoundTripRecoversAmplitudesAndPhases) { round_trip(0.0); }

TEST(RecordComponents, RoundTripWithAnObliqueDirection) { round_trip(20.0); }

TEST(RecordComponents, BandLimitsKeepOnlyTheBinsInside) {
  const RecordSetup s = make_setup(0.0);
  std::vector<double> eta(s.n);
  for (std::size_t i = 0; i < s.n; ++i)
    eta[i] = closed_form(s.components, s.x0, s.y0, s.t0 + i * s.dt);
  RecordComponentsOptions o;
  o.f_min_hz = 0.29;
  o.f_max_hz = 1.01;
  const auto got = components_from_record(eta, s.dt, o);
  ASSERT_FALSE(got.empty());
  EXPECT_GE(got.front().omega, 2.0 * kPi * 0.29);
  EXPECT_LE(got.back().omega, 2.0 * kPi * 1.01);
  EXPECT_EQ(got.size(), 29u);  // bins j = 12 .. 40 of df = 1/40 Hz
}

TEST(RecordComponents, ErrorsNameTheProblem) {
  std::vector<double> eta(100, 0.01);
  eta[17] = std::nan("");
  try {
    components_from_record(eta, 0.05, {});
    FAIL() << "a gap must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("record.elevation[17]"), std::string::npos) << e.what();
  }
  eta[17] = 0.0;
  EXPECT_THROW(components_from_record(eta, 0.0, {}), std::invalid_argument);
  RecordComponentsOptions o;
  o.direction_deg = 95.0;
  try {
    components_from_record(eta, 0.05, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("record.direction_deg = 95"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace basintwin::waves
