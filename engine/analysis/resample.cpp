#include "engine/analysis/resample.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace basintwin::analysis {

double interpolate_linear(const UniformRecord& record, double t) {
  const auto last = static_cast<std::int64_t>(record.values.size()) - 1;
  if (last < 0) throw std::invalid_argument("interpolate_linear: the record has no sample");
  const double end = record.start + static_cast<double>(last) * record.dt;
  const double position = (std::clamp(t, record.start, end) - record.start) / record.dt;
  const auto nearest = static_cast<std::int64_t>(std::llround(position));
  if (std::abs(position - static_cast<double>(nearest)) < 1e-9 && nearest >= 0 && nearest <= last) {
    return record.values[static_cast<std::size_t>(nearest)];
  }
  const auto below = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(position)), 0,
                                              std::max<std::int64_t>(last - 1, 0));
  const double fraction = position - static_cast<double>(below);
  const double a = record.values[static_cast<std::size_t>(below)];
  const double b = record.values[static_cast<std::size_t>(std::min(below + 1, last))];
  return a + (b - a) * fraction;
}

std::vector<double> resample_linear(const UniformRecord& record, double start, double dt,
                                    std::int64_t count) {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(std::max<std::int64_t>(count, 0)));
  for (std::int64_t i = 0; i < count; ++i) {
    out.push_back(interpolate_linear(record, start + static_cast<double>(i) * dt));
  }
  return out;
}

}  // namespace basintwin::analysis
