// Internal: argument checks whose messages name the field, its value and the allowed range.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace basintwin::waves::detail {

[[noreturn]] inline void fail(const std::string& field, double value, const std::string& allowed) {
  std::ostringstream msg;
  msg.precision(10);
  msg << field << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(msg.str());
}

inline void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) fail(field, value, "it must be finite");
}

inline void require_positive(const std::string& field, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) fail(field, value, "it must be finite and > 0");
}

inline void require_range(const std::string& field, double value, double lo, double hi,
                          bool lo_open, bool hi_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (hi_open ? value < hi : value <= hi);
  if (!ok) {
    std::ostringstream allowed;
    allowed.precision(10);
    allowed << "it must lie in " << (lo_open ? "(" : "[") << lo << ", " << hi
            << (hi_open ? ")" : "]");
    fail(field, value, allowed.str());
  }
}

}  // namespace basintwin::waves::detail
