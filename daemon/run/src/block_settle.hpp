#pragma once
// Block settle (run.block_settle_*, docs/daemon.md §6.2): after the encoders
// settled, block data is read and dropped for block_settle_min_s, then
// windows of block_settle_window_s are read until two consecutive window
// means of every accelerometer agree to within
// block_settle_max_change_sigma·sigma·g_model. Stand time by the block's
// sample counter. Why: the encoders settling says nothing about the block; a
// warm-up re-triggered by the move can leave an offset of a few σ in the
// dwell that no per-position check sees (docs/reliability.md, finding 11).
// Not settled within block_settle_timeout_s: kTimeout (the attempt fails);
// other codes as Acquire's.
#include "run_session.hpp"

namespace standcal::run {

Status SettleBlock(RunSession& session);

}  // namespace standcal::run
