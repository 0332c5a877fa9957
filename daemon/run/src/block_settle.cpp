#include "block_settle.hpp"

#include <fmt/format.h>

#include <array>
#include <optional>

#include "acquire.hpp"

namespace standcal::run {

Status SettleBlock(RunSession& s) {
  const settings::RunOptions& r = s.config.run;
  if (r.block_settle_min_s <= 0 && r.block_settle_window_s <= 0) return OkStatus();
  if (r.block_settle_min_s > 0)
    if (auto dropped = Acquire(s, StandSeconds(r.block_settle_min_s), false); !dropped.ok()) return dropped.error();
  if (r.block_settle_window_s <= 0) return OkStatus();
  // sigma is required for a run (checked at start-up); without it there is no scale for "settled".
  const double limit = r.block_settle_max_change_sigma * s.config.plan.sigma.value_or(0) * r.g_model;
  std::optional<std::array<double, checks::kNumAccelerometers>> previous;
  double waited = r.block_settle_min_s;
  std::string last = "no window compared";
  while (true) {
    auto window = Acquire(s, StandSeconds(r.block_settle_window_s), false);
    if (!window.ok()) return window.error();
    waited += r.block_settle_window_s;
    std::array<double, checks::kNumAccelerometers> means{};
    for (int k = 0; k < checks::kNumAccelerometers; ++k) {
      const auto& v = window->series.accel[k];
      double sum = 0;
      for (double x : v) sum += x;
      means[k] = v.empty() ? checks::kNaN : sum / double(v.size());
    }
    if (previous) {
      const checks::BlockSettleStep step = checks::CompareSettleWindows(*previous, means, limit);
      if (step.settled) return OkStatus();
      last = fmt::format("accelerometer {} window mean changed by {:.3g} > {:.3g} ({:.2f} sigma·g_model)",
                         step.worst + 1, step.change, limit, r.block_settle_max_change_sigma);
    }
    previous = means;
    if (waited + r.block_settle_window_s > r.block_settle_timeout_s + 1e-9)
      return MakeError(Error::Code::kTimeout, "the block did not settle within run.block_settle_timeout_s (" +
                                                  std::to_string(r.block_settle_timeout_s) + " s): " + last);
  }
}

}  // namespace standcal::run
