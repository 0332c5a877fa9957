#include "standcal/run/devices.hpp"

namespace standcal::run {

Status ConnectHardware(Hardware& h) {
  if (auto s = h.turntable->Connect(); !s.ok()) return s;
  if (auto s = h.turntable->Enable(); !s.ok()) return s;
  return h.block->Open();
}

}  // namespace standcal::run
