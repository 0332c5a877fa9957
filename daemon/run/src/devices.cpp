#include "standcal/run/devices.hpp"

namespace standcal::run {

namespace {
// The error of a block that could not be opened; with several blocks it
// says which one (its key and serial), with one it is the driver's as is.
Error BlockError(const Hardware& h, size_t i, Error e) {
  if (h.more_blocks.empty()) return e;
  const std::string name = i < h.block_names.size() ? h.block_names[i] : "block " + std::to_string(i + 1);
  e.message = name + ": " + e.message;
  return e;
}
}  // namespace

Status ConnectHardware(Hardware& h) {
  // The blocks first: their ports are taken exclusively (docs/protocols.md
  // §3, "One process per port"), so a second process on the same stand is
  // refused before it has said a word to the turntable — and, released, not
  // even a stop command reaches a stand another process drives.
  for (size_t i = 0; i <= h.more_blocks.size(); ++i) {
    drivers::AccelerometerBlock* b = i == 0 ? h.block.get() : h.more_blocks[i - 1].get();
    if (auto s = b->Open(); !s.ok()) {
      h.turntable.reset();
      return BlockError(h, i, s.error());
    }
  }
  if (auto s = h.turntable->Connect(); !s.ok()) return s;
  return h.turntable->Enable();
}

}  // namespace standcal::run
