#pragma once
// The turntable controller's Modbus register map (docs/protocols.md §1), with
// the documented default map as in-class defaults. Pure data and functions.
#include <cstdint>
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/drivers/status_bits.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

enum class RegType { kInt16, kUint16, kInt32, kUint32, kFloat32 };
enum class WordOrder { kBig, kLittle };  // big: high word at the lower address
const char* ToString(RegType t);         // "int16", ...
const char* ToString(WordOrder w);       // "big", "little"

// One angle held in 1 or 2 holding registers: degrees = value / scale + offset.
struct AxisRegister {
  uint16_t address = 0;
  RegType type = RegType::kInt32;
  WordOrder word_order = WordOrder::kBig;
  double scale = 10000;  // counts per degree
  double offset = 0;     // degrees
  int Words() const { return (type == RegType::kInt16 || type == RegType::kUint16) ? 1 : 2; }
};

// Decodes Words() registers starting at regs[0] (the register at `address`).
double DecodeAngle(const uint16_t* regs, const AxisRegister& reg);
// Writes Words() registers to out[0..]. kInvalidArgument if `degrees` is not
// finite or the value does not fit the register type (nothing is written then).
Status EncodeAngle(double degrees, const AxisRegister& reg, uint16_t* out);

struct CommandCodes {
  uint16_t enable = 1, disable = 2, move = 3, stop = 4, estop_reset = 5, home = 6, fault_reset = 7;
};

// Allowed |scale| (counts per degree) and |offset| (degrees) of an angle
// register; register_map.cpp says why.
inline constexpr double kMinAngleScale = 1e-3;
inline constexpr double kMaxAngleScale = 1e9;
inline constexpr double kMaxAngleOffsetDeg = 360;
// "" or what is wrong with one scale / offset ("must be …, not …").
std::string ScaleProblem(double scale);
std::string OffsetProblem(double offset);

struct RegisterMap {
  AxisRegister alpha_target{2};
  AxisRegister beta_target{4};
  AxisRegister alpha_actual{6};
  AxisRegister beta_actual{8};
  uint16_t command = 0;
  CommandCodes commands;
  uint16_t status = 1;
  StatusBits status_bits;
  uint16_t fault_code = 10;

  // Ok, or the problem: overlapping registers (naming both fields), a register
  // past address 65535, bad scale, a status bit out of range or used twice,
  // duplicate command codes.
  [[nodiscard]] Status Validate() const;
  // `section` is the `turntable.registers` mapping; missing keys keep the
  // default map. Throws config::ConfigError (also for Validate() problems).
  static RegisterMap FromYaml(const config::Section& section);
};

// Angle difference actual - target folded into [-180, 180): 360 and 0 are the same attitude.
double AngleErrorDeg(double actual_deg, double target_deg);

}  // namespace standcal::drivers
