#pragma once
// The controller's status flags as bits of a status word, shared by the
// Modbus register map (docs/protocols.md §1) and the command-set
// descriptions (§5), and their decoding into TurntableStatus.
#include <cstdint>
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

// Bit numbers 0..15 in the status word; -1 = the controller has no such bit.
struct StatusBits {
  int enabled = 0, moving = 1, in_position = 2, fault = 3, estop = 4, limit = 5, homed = 6;

  // Ok, or the problem: a bit out of range, two flags on one bit, no moving bit.
  [[nodiscard]] Status Validate() const;
  // A `bits:` mapping (enabled, moving, ...); missing keys keep `defaults`.
  static StatusBits FromYaml(const config::Section& section, const StatusBits& defaults);
};

TurntableStatus DecodeStatus(uint16_t raw, uint16_t fault_code, const StatusBits& bits);
const char* FaultCodeText(uint16_t code);  // documented fault codes, "unknown" otherwise

}  // namespace standcal::drivers
