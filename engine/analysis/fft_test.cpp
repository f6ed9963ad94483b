// The mixed-radix FFT against the definition of the DFT, evaluated directly in long double
// (an independent O(n^2) reference), for lengths that exercise every radix and their
// combinations, and the real transform against the complex one.
//
// Tolerance: the maximum error relative to the largest |X_k| must stay below 1e-14 log2(n),
// a few units of double round-off per stage (an FFT's error grows as O(eps log n); the
// direct long double sum is exact to ~1e-18 relative here). LowBinDft sums n rounded
// products directly (in blocks of 64, then over the blocks): its error grows as
// O(eps sqrt(n)) for random data, bounded here by 1e-15 sqrt(n) relative to the largest bin
// (1.1e-13 at n = 12,001; eps = 2.2e-16).
#include "engine/analysis/fft.hpp"
#include "engine/analysis/fft_detail.hpp"
#include "engine/analysis/test_signals.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

namespace basintwin::analysis::detail {
namespace {

using cd = std::complex<double>;
using cld = std::complex<long double>;

std::vector<cld> naive_dft(const std::vector<cd>& x, int sign) {
  const std::size_t n = x.size();
  std::vector<cld> out(n);
  const long double pi = std::numbers::pi_v<long double>;
  std::vector<cld> root(n);  // e^{sign 2 pi i r/n}, indexed by (j k) mod n
  for (std::size_t r = 0; r < n; ++r) {
    const long double angle =
        sign * 2 * pi * static_cast<long double>(r) / static_cast<long double>(n);
    root[r] = {std::cos(angle), std::sin(angle)};
  }
  for (std::size_t k = 0; k < n; ++k) {
    cld sum = 0;
    for (std::size_t j = 0; j < n; ++j) sum += cld(x[j].real(), x[j].imag()) * root[(j * k) % n];
    out[k] = sum;
  }
  return out;
}

std::vector<cd> random_signal(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<cd> x(n);
  for (auto& v : x) v = {u(rng), u(rng)};
  return x;
}

double relative_error(const std::vector<cd>& got, const std::vector<cld>& want) {
  long double scale = 0, err = 0;
  for (std::size_t k = 0; k < want.size(); ++k) {
    scale = std::max(scale, std::abs(want[k]));
    err = std::max(err, std::abs(cld(got[k].real(), got[k].imag()) - want[k]));
  }
  return static_cast<double>(err / scale);
}

// Runs the split-array plan on interleaved complex data.
std::vector<cd> transform(const ComplexFftPlan& plan, const std::vector<cd>& x, bool inverse) {
  const std::size_t n = x.size();
  std::vector<double> re(n), im(n), out_re(n), out_im(n), work_re(n), work_im(n);
  for (std::size_t j = 0; j < n; ++j) {
    re[j] = x[j].real();
    im[j] = x[j].imag();
  }
  const auto re_copy = re, im_copy = im;
  const ComplexFftPlan::ConstSplit in{re.data(), im.data()};
  const ComplexFftPlan::Split out{out_re.data(), out_im.data()},
      work{work_re.data(), work_im.data()};
  inverse ? plan.backward(in, out, work) : plan.forward(in, out, work);
  EXPECT_EQ(re, re_copy);  // the input is left unchanged
  EXPECT_EQ(im, im_copy);
  std::vector<cd> result(n);
  for (std::size_t j = 0; j < n; ++j) result[j] = {out_re[j], out_im[j]};
  return result;
}

double tolerance(std::size_t n) { return 1e-14 * std::max(1.0, std::log2(double(n))); }

const std::size_t kLengths[] = {1,  2,  3,  4,  5,  6,  8,   9,   10,  12,  15,  16,  20,  25,
                                27, 30, 32, 45, 60, 64, 100, 120, 125, 243, 250, 480, 1000};

TEST(ComplexFftPlan, ForwardAndBackwardMatchTheDirectSum) {
  for (std::size_t n : kLengths) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const ComplexFftPlan plan(n);
    const auto x = random_signal(n, static_cast<unsigned>(n));
    EXPECT_LT(relative_error(transform(plan, x, false), naive_dft(x, -1)), tolerance(n));
    EXPECT_LT(relative_error(transform(plan, x, true), naive_dft(x, +1)), tolerance(n));
  }
}

TEST(ComplexFftPlan, RoundTripIsIdentity) {
  const std::size_t n = 6000;  // 2^4 3 5^3: the half length of a 60 s, 200 Hz record
  const ComplexFftPlan plan(n);
  const auto x = random_signal(n, 7);
  const auto back = transform(plan, transform(plan, x, false), true);
  double err = 0;
  for (std::size_t j = 0; j < n; ++j) {
    err = std::max(err, std::abs(back[j] / static_cast<double>(n) - x[j]));
  }
  EXPECT_LT(err, tolerance(n));
}

TEST(ComplexFftPlan, RefusesLengthsWithLargePrimeFactors) {
  EXPECT_FALSE(ComplexFftPlan::supports(0));
  EXPECT_FALSE(ComplexFftPlan::supports(7));
  EXPECT_FALSE(ComplexFftPlan::supports(12001));
  EXPECT_TRUE(ComplexFftPlan::supports(12000));
  EXPECT_THROW(ComplexFftPlan(14), std::invalid_argument);
}

TEST(BluesteinFftPlan, AnyLengthMatchesTheDirectSum) {
  // Primes, a product with a large prime (12001 = 11 x 1091 is a 60 s, 200 Hz record), even
  // lengths with a factor 7, and 2-3-5 lengths the chirp-z also has to get right.
  for (std::size_t n : {1u, 2u, 3u, 7u, 11u, 13u, 14u, 97u, 154u, 360u, 1091u, 2002u}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    BluesteinFftPlan plan(n);
    const auto x = random_signal(n, static_cast<unsigned>(3 * n + 1));
    std::vector<double> re(n), im(n), out_re(n), out_im(n);
    for (std::size_t j = 0; j < n; ++j) {
      re[j] = x[j].real();
      im[j] = x[j].imag();
    }
    for (const bool inverse : {false, true}) {
      inverse ? plan.backward({re.data(), im.data()}, {out_re.data(), out_im.data()})
              : plan.forward({re.data(), im.data()}, {out_re.data(), out_im.data()});
      std::vector<cd> got(n);
      for (std::size_t k = 0; k < n; ++k) got[k] = {out_re[k], out_im[k]};
      // The chirp-z runs three transforms of length >= 2n - 1: a little more round-off.
      EXPECT_LT(relative_error(got, naive_dft(x, inverse ? +1 : -1)), 4 * tolerance(2 * n));
    }
  }
  EXPECT_THROW(BluesteinFftPlan(0), std::invalid_argument);
}

TEST(BluesteinFftPlan, RoundTripOfA60sRecordAt200Hz) {
  const std::size_t n = 12001;
  BluesteinFftPlan plan(n);
  const auto x = random_signal(n, 11);
  std::vector<double> re(n), im(n), f_re(n), f_im(n), b_re(n), b_im(n);
  for (std::size_t j = 0; j < n; ++j) {
    re[j] = x[j].real();
    im[j] = x[j].imag();
  }
  plan.forward({re.data(), im.data()}, {f_re.data(), f_im.data()});
  plan.backward({f_re.data(), f_im.data()}, {b_re.data(), b_im.data()});
  double err = 0;
  for (std::size_t j = 0; j < n; ++j) {
    err = std::max(err, std::abs(cd(b_re[j], b_im[j]) / double(n) - x[j]));
  }
  EXPECT_LT(err, 4 * tolerance(2 * n));
}

TEST(RealFftPlan, MatchesTheDirectSumOfARealSignal) {
  for (std::size_t n : {2u, 4u, 6u, 10u, 12u, 24u, 30u, 50u, 96u, 250u, 720u, 2000u}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    RealFftPlan plan(n);
    std::vector<double> x(n);
    std::mt19937 rng(static_cast<unsigned>(n));
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (auto& v : x) v = u(rng);
    std::vector<cd> spectrum;
    plan.forward(x, spectrum);
    ASSERT_EQ(spectrum.size(), n / 2 + 1);
    std::vector<cd> as_complex(x.begin(), x.end());
    auto want = naive_dft(as_complex, -1);
    want.resize(n / 2 + 1);
    EXPECT_LT(relative_error(spectrum, want), tolerance(n));

    std::vector<double> back(n);
    plan.inverse(spectrum, back);
    double err = 0;
    for (std::size_t j = 0; j < n; ++j) err = std::max(err, std::abs(back[j] - x[j]));
    EXPECT_LT(err, tolerance(n));
  }
}

TEST(RealFftPlan, ASinusoidLandsInItsBinWithAmplitudeHalfN) {
  const std::size_t n = 12000;
  RealFftPlan plan(n);
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) {
    x[j] = 0.3 * std::cos(2 * std::numbers::pi * 37.0 * double(j) / double(n) + 0.4);
  }
  std::vector<cd> spectrum;
  plan.forward(x, spectrum);
  EXPECT_NEAR(std::abs(spectrum[37]), 0.3 * n / 2, 1e-9 * n);
  EXPECT_NEAR(std::arg(spectrum[37]), 0.4, 1e-12);
  double leak = 0;
  for (std::size_t k = 0; k < spectrum.size(); ++k) {
    if (k != 37) leak = std::max(leak, std::abs(spectrum[k]));
  }
  EXPECT_LT(leak, 1e-10 * n);
}

TEST(RealFftPlan, RefusesOddAndUnsupportedLengths) {
  EXPECT_FALSE(RealFftPlan::supports(1));
  EXPECT_FALSE(RealFftPlan::supports(15));
  EXPECT_FALSE(RealFftPlan::supports(28));  // 14 = 2 * 7
  EXPECT_TRUE(RealFftPlan::supports(12000));
  EXPECT_THROW(RealFftPlan(15), std::invalid_argument);
  RealFftPlan plan(8);
  std::vector<cd> spectrum;
  std::vector<double> wrong(6);
  EXPECT_THROW(plan.forward(wrong, spectrum), std::invalid_argument);
}

// LowBinDft: the first bins of a real record, and the record synthesised from them.
std::vector<double> random_real(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> x(n);
  for (auto& v : x) v = u(rng);
  return x;
}

double low_bin_tolerance(std::size_t n) {
  return 1e-15 * std::sqrt(static_cast<double>(n)) + 1e-15;
}

// Lengths: tiny, a block and one more, primes (97, 1091), odd, 2-3-5 and the 60 s, 200 Hz
// record (12001 = 11 x 1091) and its padded length 12288.
const std::size_t kLowBinLengths[] = {2, 3, 7, 64, 65, 97, 200, 1000, 1091, 4095, 12001, 12288};

TEST(LowBinDft, ForwardMatchesTheDirectSumInLongDouble) {
  const long double pi = std::numbers::pi_v<long double>;
  for (std::size_t n : kLowBinLengths) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const LowBinDft plan(n);
    EXPECT_EQ(plan.max_bins(), std::min<std::size_t>(LowBinDft::kMaxBins, (n - 1) / 2 + 1));
    const auto x = random_real(n, static_cast<unsigned>(n + 5));
    // Split anywhere: the tail is just the rest of the record.
    const std::size_t split = n - n / 7;
    const std::span<const double> all(x);
    const std::size_t bins = plan.max_bins();
    std::vector<double> re(bins), im(bins);
    plan.forward(all.first(split), all.subspan(split), bins, re.data(), im.data());
    long double scale = 0, err = 0;
    for (std::size_t k = 0; k < bins; ++k) {
      cld sum = 0;
      for (std::size_t j = 0; j < n; ++j) {
        const long double angle = -2 * pi * static_cast<long double>((j * k) % n) / n;
        sum += static_cast<long double>(x[j]) * cld(std::cos(angle), std::sin(angle));
      }
      scale = std::max(scale, std::abs(sum));
      err = std::max(err, std::abs(cld(re[k], im[k]) - sum));
    }
    EXPECT_LT(static_cast<double>(err / scale), low_bin_tolerance(n));
  }
}

TEST(LowBinDft, InverseMatchesTheDirectSynthesisInLongDouble) {
  const long double pi = std::numbers::pi_v<long double>;
  for (std::size_t n : kLowBinLengths) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const LowBinDft plan(n);
    for (std::size_t bins : {std::size_t{0}, std::size_t{1}, std::size_t{13}, plan.max_bins()}) {
      if (bins > plan.max_bins()) continue;
      const auto re = random_real(bins, static_cast<unsigned>(bins + 1));
      auto im = random_real(bins, static_cast<unsigned>(bins + 2));
      const auto base = random_real(n, 3);
      const std::size_t out_n = n - n / 3;  // fewer samples than the plan's length
      std::vector<double> y(out_n, -1.0), rest(out_n, -1.0);
      plan.inverse(re.data(), im.data(), bins, y, base.data(), rest.data());
      long double scale = 1e-300L, err = 0;
      for (std::size_t j = 0; j < out_n; ++j) {
        long double sum = bins > 0 ? static_cast<long double>(re[0]) : 0;  // Im Y_0 ignored
        for (std::size_t k = 1; k < bins; ++k) {
          const long double angle = 2 * pi * static_cast<long double>((j * k) % n) / n;
          sum += 2 * (re[k] * std::cos(angle) - im[k] * std::sin(angle));
        }
        sum /= n;
        scale = std::max(scale, std::abs(sum));
        err = std::max(err, std::abs(y[j] - sum));
        EXPECT_EQ(rest[j], base[j] - y[j]);
      }
      if (bins > 0) {
        EXPECT_LT(static_cast<double>(err / scale), low_bin_tolerance(n)) << bins << " bins";
      } else {
        EXPECT_EQ(err, 0.0L);
      }
    }
  }
}

TEST(LowBinDft, RefusesBinsAtOrAboveNyquistAndWrongLengths) {
  const LowBinDft plan(10);  // bins 0 .. 4 lie below Nyquist (bin 5)
  EXPECT_EQ(plan.max_bins(), 5u);
  std::vector<double> x(10), re(6), im(6), y(10);
  EXPECT_THROW(plan.forward(x, {}, 6, re.data(), im.data()), std::invalid_argument);
  EXPECT_THROW(plan.forward(std::span<const double>(x).first(9), {}, 5, re.data(), im.data()),
               std::invalid_argument);
  EXPECT_THROW(plan.inverse(re.data(), im.data(), 6, y), std::invalid_argument);
  std::vector<double> too_long(11);
  EXPECT_THROW(plan.inverse(re.data(), im.data(), 5, too_long), std::invalid_argument);
  EXPECT_THROW(LowBinDft(1), std::invalid_argument);
}

// The filter's direct path against its FFT path: the same sums, so equal to round-off
// (1e-12 of the record's range), on random records and on a weakly nonlinear focused group
// (the sub/super split of test_signals.hpp), for 2-3-5, odd, prime and padded lengths.
TEST(RealGainFilter, DirectPathEqualsTheFftPath) {
  constexpr double kRelative = 1e-12;
  const double dt = 0.005;
  for (std::size_t n : {64u, 97u, 1091u, 2048u, 4095u, 12000u, 12001u}) {
    // Focused in the middle of the record.
    const auto group =
        testing::gaussian_group(0.5, 0.05, 0.3, 0.7, 1.0 / 240.0, 0.05, 0.5 * dt * double(n));
    const double fp = 0.5;
    for (const double width : {0.5 * fp, 0.0}) {
      const LowPassGain gain{fp, width};
      const RealGainFilter direct(n, dt, gain, gain.support_hz(), RealGainFilter::Path::kDirect);
      const RealGainFilter fft(n, dt, gain, gain.support_hz(), RealGainFilter::Path::kFft);
      ASSERT_TRUE(direct.direct()) << n;
      ASSERT_FALSE(fft.direct());
      const auto z = testing::analytic_record(group, 0.0, n, dt);
      for (const auto& x : {random_real(n, static_cast<unsigned>(n)),
                            testing::weakly_nonlinear(z, 0.01, 0.3, -0.1)}) {
        SCOPED_TRACE("n = " + std::to_string(n) + ", width = " + std::to_string(width));
        std::vector<double> a(n), b(n), rest_a(n), rest_b(n);
        direct.apply(x, a, rest_a.data());
        fft.apply(x, b, rest_b.data());
        const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
        const double range = *hi - *lo;
        double err = 0, rest_err = 0;
        for (std::size_t j = 0; j < n; ++j) {
          err = std::max(err, std::abs(a[j] - b[j]));
          rest_err = std::max(rest_err, std::abs(rest_a[j] - rest_b[j]));
          EXPECT_EQ(rest_a[j], x[j] - a[j]);
        }
        EXPECT_LT(err, kRelative * range);
        EXPECT_LT(rest_err, kRelative * range);
      }
    }
  }
}

TEST(RealGainFilter, TakesTheDirectPathBelowTheBreakEvenOnly) {
  // 12001 pads to 12288 (df = 1/61.44 Hz); break-even 1.7 log2(12288) = 23.1 bins.
  const LowPassGain low{0.25, 0.125};  // zero from 0.3125 Hz: bins 0 .. 19
  const RealGainFilter a(12001, 0.005, low, low.support_hz());
  EXPECT_EQ(a.bins(), 20u);
  EXPECT_TRUE(a.direct());
  const LowPassGain split{0.5, 0.25};  // zero from 0.625 Hz: bins 0 .. 38
  const RealGainFilter b(12001, 0.005, split, split.support_hz());
  EXPECT_EQ(b.bins(), 39u);
  EXPECT_FALSE(b.direct());
  EXPECT_TRUE(RealGainFilter(12001, 0.005, split, split.support_hz(), RealGainFilter::Path::kDirect)
                  .direct());
  // A cut-off at 40 Hz of a 200 Hz record keeps 40 % of the bins: never direct.
  const LowPassGain wide{40.0, 0.0};
  EXPECT_FALSE(RealGainFilter(12001, 0.005, wide, wide.support_hz(), RealGainFilter::Path::kDirect)
                   .direct());
}

TEST(PeakFrequencyOf, EqualsThePeakOfTheAmplitudeSpectrum) {
  // Odd and even lengths (the Nyquist bin counts once), the 60 s record and a 2-3-5 length.
  for (std::size_t n : {2u, 3u, 97u, 1000u, 12000u, 12001u}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const double dt = 0.005;
    const auto group =
        testing::gaussian_group(0.5, 0.05, 0.3, 0.7, 1.0 / 240.0, 0.05, 0.5 * dt * double(n));
    const auto z = testing::analytic_record(group, 0.0, n, dt);
    for (const auto& x : {random_real(n, static_cast<unsigned>(n + 9)),
                          testing::weakly_nonlinear(z, 0.0, 0.1, 0.0)}) {
      EXPECT_EQ(peak_frequency_of(x, dt), peak_frequency(amplitude_spectrum(x, dt)));
    }
  }
}

}  // namespace
}  // namespace basintwin::analysis::detail
