// JONSWAP frequency spectrum S(f) [m^2/Hz] (docs/waves.md):
//   S(f) = alpha g^2 (2 pi)^-4 f^-5 exp(-5/4 (fp/f)^4) gamma^r,
//   r = exp(-(f - fp)^2 / (2 sigma^2 fp^2)), sigma = sigma_a (f <= fp) or sigma_b (f > fp),
// with alpha chosen so that 4 sqrt(m0) = Hs exactly (m0 integrated numerically), not the
// Phillips constant of the original fit.
#pragma once

namespace basintwin::waves {

struct JonswapSpectrum {
  double hs = 0.0;        // significant wave height H_s = 4 sqrt(m0) [m], > 0
  double tp = 0.0;        // peak period T_p = 1 / fp [s], > 0
  double gamma = 3.3;     // peak enhancement factor [-], 1 (Pierson-Moskowitz) to 20
  double sigma_a = 0.07;  // peak width for f <= fp [-], (0, 1)
  double sigma_b = 0.09;  // peak width for f > fp [-], (0, 1)

  // Throws std::invalid_argument naming the field, its value and the allowed range.
  void validate() const;

  // alpha [-] such that 4 sqrt(integral of S over f from 0 to infinity) = hs.
  double alpha() const;

  // S(f) [m^2/Hz] at f [Hz]; 0 for f <= 0. Computes alpha on each call: for many
  // frequencies call alpha() once and use density(f, alpha).
  double density(double f_hz) const;
  double density(double f_hz, double alpha) const;

  // Zeroth spectral moment m0 [m^2] integrated numerically from S (equals (hs/4)^2).
  double m0() const;
};

}  // namespace basintwin::waves
