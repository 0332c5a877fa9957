#include "standcal/run/devices.hpp"

namespace standcal::run {

Status ConnectHardware(Hardware& h) {
  // The block first: its port is taken exclusively (docs/protocols.md §3,
  // "One process per port"), so a second process on the same stand is
  // refused before it has said a word to the turntable — and, released, not
  // even a stop command reaches a stand another process drives.
  if (auto s = h.block->Open(); !s.ok()) {
    h.turntable.reset();
    return s;
  }
  if (auto s = h.turntable->Connect(); !s.ok()) return s;
  return h.turntable->Enable();
}

}  // namespace standcal::run
