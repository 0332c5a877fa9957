#pragma once
// The foreground run's progress line on a terminal: position i of N, the
// phase, elapsed wall time and the ETA, rewritten in place ("\r", erase to
// the end of the line) at every phase change. Not a terminal (a pipe, a
// file, the journal): nothing, the per-position lines stay as they are.
#include <cstdio>
#include <string>

#include "standcal/common/clock.hpp"
#include "standcal/control/control_protocol.hpp"

namespace standcal::run {

// The text of the line (pure, tested): "[12/27] measuring  elapsed 3:05  ETA 4:10".
std::string FormatProgressLine(const control::StatusSnapshot& s, WallSeconds elapsed);

class ProgressLine {
 public:
  // Shown only when `enabled` (a foreground run whose standard output is a terminal).
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  static bool StdoutIsTerminal();
  void Show(const control::StatusSnapshot& s, WallSeconds elapsed);
  // Erases a shown line, so that ordinary output starts on a clean line.
  void Clear();

 private:
  bool enabled_ = false;
  bool shown_ = false;
};

}  // namespace standcal::run
