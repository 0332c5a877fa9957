// The foreground progress line: see progress_line.hpp.
#include "standcal/run/progress_line.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>

namespace standcal::run {

namespace {
std::string Clock(double s) {
  if (!std::isfinite(s) || s < 0) return "-";
  const long t = std::lround(s);
  if (t >= 3600) return fmt::format("{}:{:02d}:{:02d}", t / 3600, t / 60 % 60, t % 60);
  return fmt::format("{}:{:02d}", t / 60, t % 60);
}
}  // namespace

std::string FormatProgressLine(const control::StatusSnapshot& s, WallSeconds elapsed) {
  return fmt::format("[{}/{}] {:<10} elapsed {}  ETA {}", s.position, s.positions_total, ToString(s.phase),
                     Clock(elapsed.count()), Clock(s.eta_s));
}

bool ProgressLine::StdoutIsTerminal() { return isatty(STDOUT_FILENO) == 1; }

void ProgressLine::Show(const control::StatusSnapshot& s, WallSeconds elapsed) {
  if (!enabled_) return;
  std::printf("\r\033[K%s", FormatProgressLine(s, elapsed).c_str());
  std::fflush(stdout);
  shown_ = true;
}

void ProgressLine::Clear() {
  if (!shown_) return;
  std::printf("\r\033[K");
  shown_ = false;
}

}  // namespace standcal::run
