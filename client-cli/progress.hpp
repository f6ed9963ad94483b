// Progress of a watched run or batch on stderr: a live bar redrawn in place on a terminal,
// and otherwise (a pipe, a log file, CI) one plain line per change of state and per tenth
// of progress, so that logs stay short and readable.
#pragma once

#include <string>

#include "client-cli/options.hpp"

namespace basintwin::cli {

class ProgressDisplay {
 public:
  // `subject` names what is watched ("run 5 F11", "batch 3 pair").
  ProgressDisplay(Io& io, std::string subject);
  ~ProgressDisplay();
  ProgressDisplay(const ProgressDisplay&) = delete;
  ProgressDisplay& operator=(const ProgressDisplay&) = delete;

  void update(v1::RunState state, double fraction);
  // Ends the live line (a newline after the bar); idempotent.
  void finish();

  // The bar alone, e.g. "[##########          ]  50%" (exposed for tests).
  static std::string bar(double fraction, int width = 30);

 private:
  Io& io_;
  std::string subject_;
  v1::RunState last_state_ = v1::RUN_STATE_UNSPECIFIED;
  int last_tenth_ = -1;
  bool live_line_open_ = false;
};

}  // namespace basintwin::cli
