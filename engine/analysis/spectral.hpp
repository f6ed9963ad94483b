// Spectral tools of the analysis: amplitude spectra, the FFT Hilbert transform and envelope,
// and zero-phase (non-causal, real-gain) spectral filters. All use the library's FFT
// (fft.hpp) through one plan cache per thread, so repeated calls on records of the same
// length reuse their FFT plan.
//
// Record length and the FFT: the mixed-radix transform is fastest for lengths whose prime
// factors are 2, 3 and 5; any other length goes through Bluestein's chirp-z transform (about
// three times the cost of a 2-3-5 transform of twice the length), which is exact as well.
// Filters and the Hilbert transform of a record whose length n has a larger prime factor
// (60 s at 200 Hz with both end points is 12001 = 11 x 1091 samples) pad it to the next such
// length with a straight line from the last sample back to the first, which keeps the
// periodic extension continuous, and return the first n samples. A record of a 2-3-5 length
// is transformed as it is, so a signal that is periodic over the record is treated exactly.
// Amplitude spectra always use the record's own length (bins k / (n dt)).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace basintwin::analysis {

// True when n > 0 has no prime factor above 5.
bool is_fast_fft_length(std::size_t n);
// n itself when is_fast_fft_length(n), else the smallest multiple of 4 above n with no prime
// factor above 5 (multiples of 4, so that the real transform's half length is 2-3-5 too).
std::size_t fft_length_for(std::size_t n);

// Window applied before an amplitude spectrum.
enum class Window {
  kRectangular,  // no window: right for transient records (focused groups start and end quiet)
  kHann,         // w = 0.5 (1 - cos(2 pi j / n)): for records that do not start and end quiet
};

// One-sided amplitude spectrum: amplitude[k] at frequency_hz[k] = k df, df = 1 / (n dt),
// k = 0 .. n/2. Normalised by the window's coherent gain so that a sinusoid of amplitude a at
// a bin frequency shows as a (the mean shows as itself at k = 0). With the rectangular window
// Parseval's identity holds as mean(x^2) = sum_k c_k amplitude[k]^2 with c_0 = 1, c_k = 1/2,
// and c = 1 at the Nyquist bin of an even n (see mean_square_from_spectrum).
struct AmplitudeSpectrum {
  double df = 0.0;                   // bin spacing [Hz]
  std::vector<double> frequency_hz;  // [Hz]
  std::vector<double> amplitude;     // [unit of the signal]
  std::size_t record_length = 0;     // n, the number of samples transformed
};
// Throws std::invalid_argument for dt <= 0, an empty record or a NaN sample (naming its index).
AmplitudeSpectrum amplitude_spectrum(std::span<const double> x, double dt,
                                     Window window = Window::kRectangular);
// Mean square of the record recovered from a rectangular-window spectrum (Parseval).
double mean_square_from_spectrum(const AmplitudeSpectrum& spectrum);
// Frequency of the largest amplitude above DC [Hz] (0 for a record of fewer than 2 samples).
double peak_frequency(const AmplitudeSpectrum& spectrum);

// Hilbert transform by FFT: multiplies positive frequencies by -i and negative ones by +i,
// DC and Nyquist by 0, so that H cos(omega t) = sin(omega t).
std::vector<double> hilbert_transform(std::span<const double> x);
// Envelope |x + i H x| of a narrow-banded signal.
std::vector<double> envelope(std::span<const double> x);

// Gain of a zero-phase low-pass filter with a raised-cosine transition: 1 below
// cutoff - width/2, 0 above cutoff + width/2, 0.5 (1 + cos(pi (f - f_lo) / width)) between.
// width = 0 is a sharp (brick-wall) cut with gain 1 up to and including the cut-off.
struct LowPassGain {
  double cutoff_hz = 0.0;            // frequency of gain 1/2 [Hz]
  double transition_width_hz = 0.0;  // full width of the transition band [Hz]
  double operator()(double frequency_hz) const;
  // The gain is 0 at every frequency above this [Hz]: cutoff + width/2 (cutoff when sharp).
  double support_hz() const;
};

// Filters by multiplying the spectrum with a real gain (no phase shift, so peaks stay in
// place). Each returns as many samples as x. Throw std::invalid_argument on dt <= 0 or a
// negative cut-off or width.
std::vector<double> low_pass(std::span<const double> x, double dt, LowPassGain gain);
// Band pass = low_pass(high edge) minus low_pass(low edge); low_edge_hz = 0 keeps the mean.
std::vector<double> band_pass(std::span<const double> x, double dt, double low_edge_hz,
                              double high_edge_hz, double transition_width_hz);

}  // namespace basintwin::analysis
