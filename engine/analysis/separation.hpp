// Phase-based harmonic separation of one channel (docs/analysis.md; Fitzgerald et al. 2014,
// the reference paper section 5).
//
// Two phases: with X_0 the crest-focused and X_180 the trough-focused record,
//   odd  = (X_0 - X_180) / 2   harmonics 1, 3, 5 ... (linear, cubic, drag)
//   even = (X_0 + X_180) / 2   harmonics 0, 2, 4 ... (difference and sum frequencies)
// and the even part splits by a zero-phase spectral low-pass into
//   even_sub   = low_pass(even)     difference frequencies (set-down, slow drift)
//   even_super = even - even_sub    sum frequencies (second harmonic and above)
// so that even_sub + even_super == even exactly.
//
// Default cut-off: the peak frequency fp of the primary (odd) spectrum. A primary band
// [f1, f2] makes difference frequencies in [0, f2 - f1] and sum frequencies in [2 f1, 2 f2];
// the two do not overlap while f2 < 3 f1, and any cut-off in the gap (f2 - f1, 2 f1) separates
// them. For a peaked spectrum the difference energy sits below about fp/2 and the sum energy
// around 2 fp; fp lies in the middle of the gap, with equal margin on both sides, and even
// has (by construction) no first-harmonic energy at fp. The default transition is a raised
// cosine of width fp/2 (0.75 fp .. 1.25 fp), which keeps the filter's impulse response short
// (no long Gibbs ringing around the focus time) while staying inside the gap.
// Leakage: a component at frequency f of even_sub keeps gain G(f) and loses 1 - G(f) to
// even_super (and vice versa), G the LowPassGain; components outside the transition band are
// separated exactly (to round-off) when the record is periodic or quiet at both ends.
//
// Four phases: X_0, X_90, X_180, X_270 with the convention of docs/conventions.md (a component
// cos(k.x - omega t + phi + psi), the record of phase psi lags by psi), H the FFT Hilbert
// transform (H cos = sin in time):
//   h0 = (X_0 + X_90 + X_180 + X_270) / 4               mean and difference frequencies
//   h1 = (X_0 - H X_90 - X_180 + H X_270) / 4           first harmonic (and 5th, ...)
//   h2 = (X_0 - X_90 + X_180 - X_270) / 4               second harmonic (sum frequencies)
//   h3 = (X_0 + H X_90 - X_180 - H X_270) / 4           third harmonic
#pragma once

#include <span>
#include <string>
#include <vector>

#include "engine/analysis/spectral.hpp"

namespace basintwin::analysis {

// How the even part is split into even_sub and even_super.
struct SplitOptions {
  // Cut-off frequency [Hz] (gain 1/2) between even_sub and even_super. 0 selects the default,
  // cutoff_factor * fp, with fp the peak frequency of the primary (odd) spectrum.
  double cutoff_hz = 0.0;

  // The default cut-off as a multiple of fp [-]; used only when cutoff_hz = 0. Must be in
  // (0, 2): the sum band is centred on 2 fp.
  double cutoff_factor = 1.0;

  // Full width of the raised-cosine transition as a fraction of the cut-off [-]. 0 gives a
  // sharp (brick-wall) cut. Must be in [0, 2) so that the transition stays above 0 Hz.
  double transition_fraction = 0.5;

  // Peak frequency fp [Hz] of the primary spectrum for the default cut-off. 0: estimated from
  // the amplitude spectrum of the odd part (of the reference channel in a multi-channel
  // decomposition).
  double peak_frequency_hz = 0.0;

  // Throws std::invalid_argument naming the field, its value and the constraint.
  void validate() const;
};

// The resolved filter of a split.
struct SplitFilter {
  double cutoff_hz = 0.0;            // gain 1/2 [Hz]
  double transition_width_hz = 0.0;  // full width of the raised cosine [Hz]
  LowPassGain gain() const { return {cutoff_hz, transition_width_hz}; }
};
// The filter chosen by options for a primary spectrum peaking at fp_hz (used when
// options.cutoff_hz = 0 and options.peak_frequency_hz = 0). Throws when no cut-off can be
// chosen (fp_hz <= 0 with no explicit cut-off or peak frequency).
SplitFilter resolve_split_filter(const SplitOptions& options, double fp_hz);

struct EvenSplit {
  std::vector<double> sub;    // even_sub: below the cut-off
  std::vector<double> super;  // even_super: even - even_sub
};
EvenSplit split_even(std::span<const double> even, double dt, SplitFilter filter);

struct TwoPhaseParts {
  std::vector<double> odd, even, even_sub, even_super;
};
// Odd and even parts only (pointwise, NaN where an input is NaN). Throws std::invalid_argument
// when the lengths differ.
TwoPhaseParts separate_odd_even(std::span<const double> crest, std::span<const double> trough);
// Odd, even and the sub/super split with the given filter (inputs must be free of NaN).
TwoPhaseParts separate_two_phase(std::span<const double> crest, std::span<const double> trough,
                                 double dt, SplitFilter filter);

struct FourPhaseParts {
  std::vector<double> h0, h1, h2, h3;
};
// The four-phase separation above (inputs of equal length, free of NaN).
FourPhaseParts separate_four_phase(std::span<const double> x0, std::span<const double> x90,
                                   std::span<const double> x180, std::span<const double> x270);

namespace detail {
// Internal (the decomposition): separate_four_phase into h0..h3, resized to the inputs'
// length, so that a caller that allocated them already keeps that memory.
void separate_four_phase_into(std::span<const double> x0, std::span<const double> x90,
                              std::span<const double> x180, std::span<const double> x270,
                              std::vector<double>& h0, std::vector<double>& h1,
                              std::vector<double>& h2, std::vector<double>& h3);
}  // namespace detail

}  // namespace basintwin::analysis
