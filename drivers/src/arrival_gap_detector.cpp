#include "standcal/drivers/arrival_gap_detector.hpp"

#include <algorithm>
#include <cmath>

namespace standcal::drivers {

uint64_t ArrivalGapDetector::Arrived(double t, uint64_t n) {
  if (n == 0) return 0;
  if (!anchored_) {
    // The newest sample of this batch is the anchor: everything older in it
    // arrived late by definition.
    anchored_ = true;
    anchor_t_ = t;
    since_ = 0;
    pending_ = false;
    quiet_since_ = t;
    return 0;
  }
  since_ += static_cast<double>(n);
  const double deficit = (t - anchor_t_) * rate_ - since_;
  if (deficit < 0) {  // early: a better anchor
    anchor_t_ = t;
    since_ = 0;
    pending_ = false;
    quiet_since_ = t;
    return 0;
  }
  if (deficit < kThreshold) {
    pending_ = false;
    if (t - quiet_since_ >= confirm_s_) {
      // A device clock slightly slower than nominal lets D creep up without a
      // gap; re-anchoring here forgets that creep (well under one sample per
      // confirm_s for any crystal clock).
      anchor_t_ = t;
      since_ = 0;
      quiet_since_ = t;
    }
    return 0;
  }
  if (!pending_) {
    pending_ = true;
    pending_t_ = t;
    pending_min_ = deficit;
    pending_batches_ = 1;
    return 0;
  }
  pending_min_ = std::min(pending_min_, deficit);
  if (++pending_batches_ < kConfirmBatches || t - pending_t_ < confirm_s_) return 0;
  const auto missing = static_cast<uint64_t>(std::floor(pending_min_ + (1 - kThreshold)));
  since_ += static_cast<double>(missing);
  pending_ = false;
  quiet_since_ = t;
  return missing;
}

}  // namespace standcal::drivers
