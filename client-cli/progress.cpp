#include "client-cli/progress.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

#include "client-cli/output.hpp"

namespace basintwin::cli {

ProgressDisplay::ProgressDisplay(Io& io, std::string subject)
    : io_(io), subject_(std::move(subject)) {}

ProgressDisplay::~ProgressDisplay() { finish(); }

std::string ProgressDisplay::bar(double fraction, int width) {
  const double f = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  const int filled = static_cast<int>(std::floor(f * width));
  std::string text = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                     std::string(static_cast<std::size_t>(width - filled), ' ') + "] ";
  const std::string pct = percent(f);
  return text + std::string(4 - std::min<std::size_t>(4, pct.size()), ' ') + pct;
}

void ProgressDisplay::update(v1::RunState state, double fraction) {
  if (io_.err_is_terminal) {
    // \r and "erase to end of line" redraw the bar in place.
    io_.err << "\r\033[K" << subject_ << " " << bar(fraction) << " " << state_word(state, io_.color)
            << std::flush;
    live_line_open_ = true;
    last_state_ = state;
    return;
  }
  const int tenth = static_cast<int>(std::floor(std::clamp(fraction, 0.0, 1.0) * 10.0));
  if (state == last_state_ && tenth == last_tenth_) return;
  io_.err << subject_ << ": " << state_name(state) << " " << percent(fraction) << "\n";
  io_.err.flush();
  last_state_ = state;
  last_tenth_ = tenth;
}

void ProgressDisplay::finish() {
  if (live_line_open_) {
    io_.err << "\n" << std::flush;
    live_line_open_ = false;
  }
}

}  // namespace basintwin::cli
