#include "standcal/drivers/status_bits.hpp"

#include <utility>
#include <vector>

#include "standcal/config/section.hpp"

namespace standcal::drivers {

Status StatusBits::Validate() const {
  const std::vector<std::pair<const char*, int>> bits = {
      {"enabled", enabled}, {"moving", moving}, {"in_position", in_position}, {"fault", fault}, {"estop", estop},
      {"limit", limit},     {"homed", homed}};
  for (size_t i = 0; i < bits.size(); ++i) {
    if (bits[i].second < -1 || bits[i].second > 15)
      return InvalidArgument(std::string("status bit ") + bits[i].first + " must be 0..15 (or -1: not present)");
    for (size_t j = i + 1; j < bits.size(); ++j)
      if (bits[i].second >= 0 && bits[i].second == bits[j].second)
        return InvalidArgument(std::string("status bits ") + bits[i].first + " and " + bits[j].first +
                               " are both bit " + std::to_string(bits[i].second));
  }
  if (moving < 0) return InvalidArgument("status bit moving is required");
  return OkStatus();
}

StatusBits StatusBits::FromYaml(const config::Section& s, const StatusBits& d) {
  s.RejectUnknownKeys({"enabled", "moving", "in_position", "fault", "estop", "limit", "homed"});
  auto bit = [&](const char* key, int def) { return static_cast<int>(s.Integer(key, def, -1, 15)); };
  StatusBits b;
  b.enabled = bit("enabled", d.enabled);
  b.moving = bit("moving", d.moving);
  b.in_position = bit("in_position", d.in_position);
  b.fault = bit("fault", d.fault);
  b.estop = bit("estop", d.estop);
  b.limit = bit("limit", d.limit);
  b.homed = bit("homed", d.homed);
  return b;
}

TurntableStatus DecodeStatus(uint16_t raw, uint16_t fault_code, const StatusBits& b) {
  auto bit = [raw](int n) { return n >= 0 && ((raw >> n) & 1u) != 0; };
  TurntableStatus s;
  s.enabled = bit(b.enabled);
  s.moving = bit(b.moving);
  s.in_position = bit(b.in_position);
  s.fault = bit(b.fault);
  s.estop = bit(b.estop);
  s.limit = bit(b.limit);
  s.homed = bit(b.homed);
  s.fault_code = fault_code;
  s.raw = raw;
  return s;
}

const char* FaultCodeText(uint16_t code) {
  switch (code) {
    case 0:
      return "none";
    case 1:
      return "following error / stall";
    case 2:
      return "e-stop";
    case 3:
      return "limit";
    case 4:
      return "drive fault";
  }
  return "unknown fault code";
}

}  // namespace standcal::drivers
