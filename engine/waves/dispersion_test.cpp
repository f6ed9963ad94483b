// Dispersion relation omega^2 = g k tanh(k h).
// Sources and tolerances:
//  - Residual: the solution satisfies the relation to 1e-14 relative (Newton to machine
//    precision is the contract).
//  - Limits: deep water k -> omega^2/g when kh > 20 (tanh(20) = 1 - 8e-18); shallow water
//    k -> omega / sqrt(g h) with relative error ~ (kh)^2/6 for kh = 1e-3, so 1e-6.
//  - Published table: Wiegel (1954) / US Army Shore Protection Manual (1984), Table C-1:
//    h/L0 = 0.10 gives h/L = 0.1410 (4 printed digits, so half a unit of the last digit).
//  - docs/waves.md: group speeds in the paper's basin (h = 3 m), F11 Tp = 2.024 s
//    about 1.6 m/s and F14 Tp = 2.245 s about 1.9 m/s (1.62 and 1.86 computed: +-0.05).
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/waves/dispersion.hpp"
#include "tests/testing/closeness.hpp"

namespace bw = basintwin::waves;

TEST(Dispersion, SatisfiesRelationToMachinePrecision) {
  constexpr double kResidualTol = 1e-14;
  for (double depth : {0.01, 0.5, 3.0, 200.0, 5000.0}) {
    for (double omega : {1e-3, 0.1, 1.0, 3.1, 10.0, 50.0}) {
      const double k = bw::wave_number(omega, depth);
      const double lhs = omega * omega;
      const double rhs = bw::kGravity * k * std::tanh(k * depth);
      EXPECT_CLOSE(rhs, lhs, kResidualTol, 0.0) << "omega " << omega << " depth " << depth;
    }
  }
}

TEST(Dispersion, DeepAndShallowLimits) {
  const double omega = 6.0;
  EXPECT_CLOSE(bw::wave_number(omega, 100.0), omega * omega / bw::kGravity, 1e-14, 0.0);
  const double depth = 1.0;
  const double omega_shallow = 1e-3 * std::sqrt(bw::kGravity / depth);  // kh = 1e-3
  EXPECT_CLOSE(bw::wave_number(omega_shallow, depth),
               omega_shallow / std::sqrt(bw::kGravity * depth), 1e-6, 0.0);
}

TEST(Dispersion, ShoreProtectionManualTable) {
  // h / L0 = 0.10, with L0 = g T^2 / (2 pi): the table gives h / L = 0.1410.
  const double depth = 3.0;
  const double l0 = depth / 0.10;
  const double period = std::sqrt(2.0 * std::numbers::pi * l0 / bw::kGravity);
  const double k = bw::wave_number(2.0 * std::numbers::pi / period, depth);
  const double h_over_l = depth * k / (2.0 * std::numbers::pi);
  EXPECT_NEAR(h_over_l, 0.1410, 0.00005);
}

TEST(Dispersion, GroupSpeedsOfThePaperBasin) {
  const double depth = 3.0;
  const double k11 = bw::wave_number(2.0 * std::numbers::pi / 2.024, depth);
  const double k14 = bw::wave_number(2.0 * std::numbers::pi / 2.245, depth);
  EXPECT_NEAR(bw::group_speed(k11, depth), 1.6, 0.05);
  EXPECT_NEAR(bw::group_speed(k14, depth), 1.9, 0.05);
  // Group speed lies between c/2 (deep) and c (shallow).
  for (double k : {k11, k14}) {
    const double c = bw::phase_speed(k, depth);
    EXPECT_GT(bw::group_speed(k, depth), 0.5 * c);
    EXPECT_LT(bw::group_speed(k, depth), c);
  }
  EXPECT_CLOSE(bw::angular_frequency(k14, depth), 2.0 * std::numbers::pi / 2.245, 1e-14, 0.0);
}

TEST(Dispersion, RejectsBadArgumentsNamingThem) {
  try {
    bw::wave_number(1.0, -3.0);
    FAIL() << "negative depth accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("depth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(bw::wave_number(-1.0, 3.0), std::invalid_argument);
  EXPECT_THROW(bw::wave_number(std::nan(""), 3.0), std::invalid_argument);
  EXPECT_EQ(bw::wave_number(0.0, 3.0), 0.0);
}
