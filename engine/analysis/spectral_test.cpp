// Spectra, Hilbert transform and zero-phase filters.
// Sources: Parseval's identity for the DFT; the DFT of a sinusoid on a bin (amplitude a in
// one bin, exactly, for the rectangular and the Hann window, whose transform is zero beyond
// bin 1); H cos = sin (definition of the Hilbert transform) and Bedrosian's theorem for a
// narrow-band packet g(t) cos(omega t): H = g sin when g's spectrum lies below omega.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "engine/analysis/spectral.hpp"
#include "tests/testing/closeness.hpp"

namespace ba = basintwin::analysis;
namespace bt = basintwin::testing;
using std::numbers::pi;

namespace {
// FFT round-off on records of a few thousand samples of order-one values.
constexpr double kRoundOff = 1e-12;
}  // namespace

TEST(Spectral, FastLengths) {
  EXPECT_TRUE(ba::is_fast_fft_length(12000));
  EXPECT_FALSE(ba::is_fast_fft_length(12001));
  EXPECT_EQ(ba::fft_length_for(12000), 12000u);
  EXPECT_EQ(ba::fft_length_for(12001), 12288u);  // 2^12 * 3, the next multiple of 4 that is 2-3-5
  EXPECT_EQ(ba::fft_length_for(7), 8u);
}

TEST(Spectral, SinusoidShowsItsAmplitude) {
  const std::size_t n = 1000;
  const double dt = 0.01;  // df = 0.1 Hz
  const double a = 0.37, f = 2.3, mean = 0.05;
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) x[j] = mean + a * std::cos(2 * pi * f * j * dt + 0.4);
  for (auto window : {ba::Window::kRectangular, ba::Window::kHann}) {
    const auto s = ba::amplitude_spectrum(x, dt, window);
    ASSERT_EQ(s.amplitude.size(), n / 2 + 1);
    EXPECT_CLOSE(s.df, 0.1, 1e-14, 0.0);
    EXPECT_CLOSE(s.amplitude[23], a, kRoundOff, 0.0);
    EXPECT_CLOSE(s.amplitude[0], mean, kRoundOff, 0.0);
    EXPECT_CLOSE(ba::peak_frequency(s), f, 1e-12, 0.0);
    EXPECT_LT(s.amplitude[40], kRoundOff);  // far from the line: nothing
  }
}

TEST(Spectral, ParsevalOnNoise) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.3, 1.0);
  for (std::size_t n : {4096u, 1001u}) {  // even (a Nyquist bin) and odd length
    std::vector<double> x(n);
    double ms = 0.0;
    for (auto& v : x) {
      v = noise(rng);
      ms += v * v;
    }
    ms /= static_cast<double>(n);
    const auto s = ba::amplitude_spectrum(x, 0.005);
    EXPECT_CLOSE(ba::mean_square_from_spectrum(s), ms, kRoundOff, 0.0) << "n = " << n;
  }
}

TEST(Spectral, SinusoidsOnBinsOfA12001SampleRecord) {
  // 12001 = 11 x 1091: the spectrum goes through the chirp-z transform. Two sinusoids on bins
  // 50 and 2001 show their amplitudes exactly (to round-off) and nothing leaks elsewhere.
  const std::size_t n = 12001;
  const double dt = 0.005;
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double t = static_cast<double>(j) / static_cast<double>(n);
    x[j] = 0.07 * std::cos(2 * std::numbers::pi * 50 * t + 0.3) +
           0.002 * std::sin(2 * std::numbers::pi * 2001 * t);
  }
  const auto s = ba::amplitude_spectrum(x, dt);
  ASSERT_EQ(s.amplitude.size(), n / 2 + 1);
  EXPECT_CLOSE(s.amplitude[50], 0.07, 1e-12, 0.0);
  EXPECT_CLOSE(s.amplitude[2001], 0.002, 1e-10, 0.0);
  double leak = 0.0;
  for (std::size_t k = 0; k < s.amplitude.size(); ++k) {
    if (k != 50 && k != 2001) leak = std::max(leak, s.amplitude[k]);
  }
  EXPECT_LT(leak, 1e-14);
}

TEST(Spectral, RejectsNanAndBadStep) {
  std::vector<double> x(16, 1.0);
  EXPECT_THROW(ba::amplitude_spectrum(x, 0.0), std::invalid_argument);
  x[5] = std::nan("");
  try {
    ba::amplitude_spectrum(x, 0.1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 5"), std::string::npos) << e.what();
  }
}

TEST(Spectral, HilbertOfCosineIsSine) {
  const std::size_t n = 2000;
  const double dt = 0.01;
  std::vector<double> c(n), s(n);
  for (std::size_t j = 0; j < n; ++j) {
    // 7 and 31 whole periods over the record, plus a mean that H removes.
    c[j] = 0.2 + std::cos(2 * pi * 7 * j / n + 0.3) + 0.5 * std::cos(2 * pi * 31 * j / n);
    s[j] = std::sin(2 * pi * 7 * j / n + 0.3) + 0.5 * std::sin(2 * pi * 31 * j / n);
  }
  EXPECT_TRUE(bt::ArraysClose(ba::hilbert_transform(c), s, {0.0, kRoundOff, 0.0}));
  (void)dt;
}

TEST(Spectral, HilbertOfAPacketOnAPaddedLength) {
  // 12001 samples (not a 2-3-5 length): the padded path. A Gaussian packet quiet at both ends;
  // Bedrosian: H[g cos] = g sin up to g's spectral tail beyond omega, exp(-(omega s)^2 / 2)
  // with omega s = 2 pi 0.5 Hz * 4 s, about 1e-27: round-off decides.
  const std::size_t n = 12001;
  const double dt = 0.005, t0 = 30.0, width = 4.0, f = 0.5;
  std::vector<double> x(n), expected(n), env(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double t = j * dt;
    const double g = std::exp(-0.5 * (t - t0) * (t - t0) / (width * width));
    x[j] = g * std::cos(2 * pi * f * (t - t0));
    expected[j] = g * std::sin(2 * pi * f * (t - t0));
    env[j] = g;
  }
  EXPECT_TRUE(bt::ArraysClose(ba::hilbert_transform(x), expected, {0.0, 1e-10, 0.0}));
  EXPECT_TRUE(bt::ArraysClose(ba::envelope(x), env, {0.0, 1e-10, 0.0}));
}

TEST(Spectral, LowPassGainShape) {
  const ba::LowPassGain g{1.0, 0.4};
  EXPECT_EQ(g(0.0), 1.0);
  EXPECT_EQ(g(0.8), 1.0);
  EXPECT_CLOSE(g(1.0), 0.5, 1e-15, 0.0);
  EXPECT_EQ(g(1.2), 0.0);
  EXPECT_CLOSE(g(0.9) + g(1.1), 1.0, 1e-15, 0.0);  // raised cosine is antisymmetric about 1/2
  const ba::LowPassGain sharp{1.0, 0.0};
  EXPECT_EQ(sharp(1.0), 1.0);
  EXPECT_EQ(sharp(1.0000001), 0.0);
}

TEST(Spectral, ZeroPhaseFiltersKeepPhase) {
  // Two whole-period tones at 0.5 and 3 Hz: the low-pass at 1 Hz returns the slow one in
  // phase (no shift: a zero-phase filter), the band-pass 2..4 Hz the fast one.
  const std::size_t n = 4000;
  const double dt = 0.005;  // 20 s record: 0.5 Hz and 3 Hz are bins 10 and 60
  std::vector<double> x(n), slow(n), fast(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double t = j * dt;
    slow[j] = 0.1 + std::sin(2 * pi * 0.5 * t + 1.0);
    fast[j] = 0.3 * std::cos(2 * pi * 3.0 * t - 0.2);
    x[j] = slow[j] + fast[j];
  }
  EXPECT_TRUE(bt::ArraysClose(ba::low_pass(x, dt, {1.0, 0.5}), slow, {0.0, kRoundOff, 0.0}));
  EXPECT_TRUE(bt::ArraysClose(ba::band_pass(x, dt, 2.0, 4.0, 0.5), fast, {0.0, kRoundOff, 0.0}));
  EXPECT_THROW(ba::low_pass(x, dt, {-1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(ba::band_pass(x, dt, 3.0, 2.0, 0.0), std::invalid_argument);
}
