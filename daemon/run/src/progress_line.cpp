// The foreground progress line: see progress_line.hpp.
#include "standcal/run/progress_line.hpp"

#include <unistd.h>

#include <cmath>

namespace standcal::run {

namespace {
std::string Clock(double s) {
  if (!std::isfinite(s) || s < 0) return "-";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

std::string FormatProgressLine(const control::StatusSnapshot& s, WallSeconds elapsed) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "[%d/%d] %-10s elapsed %s  ETA %s", s.position, s.positions_total, ToString(s.phase),
                Clock(elapsed.count()).c_str(), Clock(s.eta_s).c_str());
  return buf;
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
