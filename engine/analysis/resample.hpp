// Resampling a uniformly sampled record onto another uniform grid, by linear interpolation:
// how two records with different sampling (a measured run at 100 Hz against a simulation at
// 200 Hz, or a record that starts later) are set side by side for a comparison.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace basintwin::analysis {

// A uniformly sampled record: samples x[i] at start + i dt [s], dt > 0.
struct UniformRecord {
  std::span<const double> values;
  double start = 0.0;
  double dt = 0.0;
};

// The record's value at time t, linear between the two samples around t. A t outside the
// record's span takes the nearest end sample. A t on a sample (to 1e-9 of a step) takes that
// sample exactly, so records on equal grids compare sample for sample. Needs >= 1 sample.
double interpolate_linear(const UniformRecord& record, double t);

// The record at the count times start + i dt (i = 0 .. count - 1), each as interpolate_linear.
std::vector<double> resample_linear(const UniformRecord& record, double start, double dt,
                                    std::int64_t count);

}  // namespace basintwin::analysis
