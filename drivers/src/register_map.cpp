#include "standcal/drivers/register_map.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include "standcal/config/section.hpp"

namespace standcal::drivers {

const char* ToString(RegType t) {
  switch (t) {
    case RegType::kInt16:
      return "int16";
    case RegType::kUint16:
      return "uint16";
    case RegType::kInt32:
      return "int32";
    case RegType::kUint32:
      return "uint32";
    case RegType::kFloat32:
      return "float32";
  }
  return "?";
}
const char* ToString(WordOrder w) { return w == WordOrder::kBig ? "big" : "little"; }

namespace {
uint32_t Join(const uint16_t* r, WordOrder w) {
  return w == WordOrder::kBig ? (static_cast<uint32_t>(r[0]) << 16 | r[1]) : (static_cast<uint32_t>(r[1]) << 16 | r[0]);
}
void Split(uint32_t v, WordOrder w, uint16_t* out) {
  const auto hi = static_cast<uint16_t>(v >> 16), lo = static_cast<uint16_t>(v & 0xFFFF);
  if (w == WordOrder::kBig) {
    out[0] = hi;
    out[1] = lo;
  } else {
    out[0] = lo;
    out[1] = hi;
  }
}
std::string Num(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}
}  // namespace

// Why bounded and not just finite and non-zero: DecodeAngle divides the raw
// register value (up to ±3.4e38 for float32, ±4.3e9 for 32-bit integers) by
// the scale, so a tiny or subnormal scale (1e-310) turns a legal register
// value into ±inf degrees, and AngleErrorDeg(inf, target) is NaN, which
// compares false against every deadband. A huge scale makes one count a
// vanishing angle and EncodeAngle's products overflow. Real encoders have
// 1e0–1e7 counts per degree (2^32 counts per revolution is 1.2e7), so the
// allowed range leaves three decades either side; within it every integer
// register value decodes to a finite angle and back exactly.
std::string ScaleProblem(double scale) {
  const double a = std::abs(scale);
  if (!std::isfinite(scale) || !(a >= kMinAngleScale && a <= kMaxAngleScale))
    return "must be a number with 1e-3 <= |scale| <= 1e9 (counts per degree; negative reverses the axis), not " +
           Num(scale);
  return "";
}
// An offset beyond one turn is a unit mistake (counts instead of degrees);
// the angles it shifts are within [-360, 720] everywhere else. (The texts
// spell out kMinAngleScale, kMaxAngleScale and kMaxAngleOffsetDeg.)
std::string OffsetProblem(double offset) {
  if (!std::isfinite(offset) || !(std::abs(offset) <= kMaxAngleOffsetDeg))
    return "must be a number of degrees with |offset| <= 360, not " + Num(offset);
  return "";
}

double DecodeAngle(const uint16_t* regs, const AxisRegister& reg) {
  double raw = 0;
  switch (reg.type) {
    case RegType::kInt16:
      raw = static_cast<int16_t>(regs[0]);
      break;
    case RegType::kUint16:
      raw = regs[0];
      break;
    case RegType::kInt32:
      raw = static_cast<int32_t>(Join(regs, reg.word_order));
      break;
    case RegType::kUint32:
      raw = Join(regs, reg.word_order);
      break;
    case RegType::kFloat32: {
      const uint32_t bits = Join(regs, reg.word_order);
      float f;
      std::memcpy(&f, &bits, sizeof f);
      raw = f;
      break;
    }
  }
  return raw / reg.scale + reg.offset;
}

Status EncodeAngle(double degrees, const AxisRegister& reg, uint16_t* out) {
  if (!std::isfinite(degrees))
    return MakeError(Error::Code::kInvalidArgument, "angle " + Num(degrees) + " is not a finite number");
  const double value = (degrees - reg.offset) * reg.scale;
  auto fits = [&](double lo, double hi) -> Status {
    const double v = reg.type == RegType::kFloat32 ? value : std::round(value);
    if (v < lo || v > hi)
      return MakeError(Error::Code::kInvalidArgument, "angle " + Num(degrees) + " deg is " + Num(value) +
                                                          " counts at scale " + Num(reg.scale) + " offset " +
                                                          Num(reg.offset) + "; does not fit " + ToString(reg.type) +
                                                          " [" + Num(lo) + ", " + Num(hi) + "]");
    return OkStatus();
  };
  switch (reg.type) {
    case RegType::kInt16: {
      const double v = std::round(value);
      if (auto s = fits(-32768, 32767); !s.ok()) return s;
      out[0] = static_cast<uint16_t>(static_cast<int16_t>(v));
      return OkStatus();
    }
    case RegType::kUint16: {
      const double v = std::round(value);
      if (auto s = fits(0, 65535); !s.ok()) return s;
      out[0] = static_cast<uint16_t>(v);
      return OkStatus();
    }
    case RegType::kInt32: {
      const double v = std::round(value);
      if (auto s = fits(-2147483648.0, 2147483647.0); !s.ok()) return s;
      Split(static_cast<uint32_t>(static_cast<int32_t>(v)), reg.word_order, out);
      return OkStatus();
    }
    case RegType::kUint32: {
      const double v = std::round(value);
      if (auto s = fits(0, 4294967295.0); !s.ok()) return s;
      Split(static_cast<uint32_t>(v), reg.word_order, out);
      return OkStatus();
    }
    case RegType::kFloat32: {
      const double mx = std::numeric_limits<float>::max();
      if (auto s = fits(-mx, mx); !s.ok()) return s;
      const float f = static_cast<float>(value);
      uint32_t bits;
      std::memcpy(&bits, &f, sizeof bits);
      Split(bits, reg.word_order, out);
      return OkStatus();
    }
  }
  return MakeError(Error::Code::kInternal, "unknown register type");
}

Status RegisterMap::Validate() const {
  struct Field {
    const char* name;
    uint32_t address;
    int words;
  };
  const std::vector<Field> f = {
      {"alpha_target", alpha_target.address, alpha_target.Words()},
      {"beta_target", beta_target.address, beta_target.Words()},
      {"alpha_actual", alpha_actual.address, alpha_actual.Words()},
      {"beta_actual", beta_actual.address, beta_actual.Words()},
      {"command", command, 1},
      {"status", status, 1},
      {"fault_code", fault_code, 1},
  };
  auto range = [](const Field& x) {
    return x.words == 1 ? std::to_string(x.address)
                        : std::to_string(x.address) + "-" + std::to_string(x.address + x.words - 1);
  };
  for (size_t i = 0; i < f.size(); ++i) {
    if (f[i].address + f[i].words - 1 > 65535)
      return InvalidArgument(std::string(f[i].name) + " (" + range(f[i]) + ") goes past register 65535");
    for (size_t j = i + 1; j < f.size(); ++j) {
      const bool overlap = f[i].address < f[j].address + f[j].words && f[j].address < f[i].address + f[i].words;
      if (overlap)
        return InvalidArgument(std::string("registers overlap: ") + f[i].name + " (" + range(f[i]) + ") and " +
                               f[j].name + " (" + range(f[j]) + ")");
    }
  }
  for (auto [name, r] : {std::pair{"alpha_target", &alpha_target}, std::pair{"beta_target", &beta_target},
                         std::pair{"alpha_actual", &alpha_actual}, std::pair{"beta_actual", &beta_actual}}) {
    if (auto e = ScaleProblem(r->scale); !e.empty()) return InvalidArgument(std::string(name) + ".scale " + e);
    if (auto e = OffsetProblem(r->offset); !e.empty()) return InvalidArgument(std::string(name) + ".offset " + e);
  }
  if (Status e = status_bits.Validate(); !e) return e;
  const std::vector<std::pair<const char*, uint16_t>> codes = {{"enable", commands.enable},
                                                               {"disable", commands.disable},
                                                               {"move", commands.move},
                                                               {"stop", commands.stop},
                                                               {"estop_reset", commands.estop_reset},
                                                               {"home", commands.home},
                                                               {"fault_reset", commands.fault_reset}};
  for (size_t i = 0; i < codes.size(); ++i)
    for (size_t j = i + 1; j < codes.size(); ++j)
      if (codes[i].second == codes[j].second)
        return InvalidArgument(std::string("command codes ") + codes[i].first + " and " + codes[j].first +
                               " are both " + std::to_string(codes[i].second));
  return OkStatus();
}

namespace {
AxisRegister AxisFromYaml(const config::Section& parent, const std::string& key, AxisRegister d) {
  const config::Section s = parent.Child(key);
  s.RejectUnknownKeys({"address", "type", "word_order", "scale", "offset"});
  d.address = static_cast<uint16_t>(s.Integer("address", d.address, 0, 65535));
  const std::string t = s.Choice("type", {"int16", "uint16", "int32", "uint32", "float32"}, ToString(d.type));
  d.type = t == "int16"     ? RegType::kInt16
           : t == "uint16"  ? RegType::kUint16
           : t == "uint32"  ? RegType::kUint32
           : t == "float32" ? RegType::kFloat32
                            : RegType::kInt32;
  d.word_order = s.Choice("word_order", {"big", "little"}, ToString(d.word_order)) == "little" ? WordOrder::kLittle
                                                                                               : WordOrder::kBig;
  d.scale = s.Number("scale", d.scale);
  // Checked here as well as in Validate() so the message names the key.
  if (auto e = ScaleProblem(d.scale); !e.empty()) s.Fail("scale", "expected counts per degree: " + e);
  d.offset = s.Number("offset", d.offset);
  if (auto e = OffsetProblem(d.offset); !e.empty()) s.Fail("offset", "expected degrees: " + e);
  return d;
}
uint16_t U16(const config::Section& s, const char* key, uint16_t d) {
  return static_cast<uint16_t>(s.Integer(key, d, 0, 65535));
}
}  // namespace

RegisterMap RegisterMap::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys(
      {"alpha_target", "beta_target", "alpha_actual", "beta_actual", "command", "status", "fault_code"});
  RegisterMap m;
  m.alpha_target = AxisFromYaml(s, "alpha_target", m.alpha_target);
  m.beta_target = AxisFromYaml(s, "beta_target", m.beta_target);
  m.alpha_actual = AxisFromYaml(s, "alpha_actual", m.alpha_actual);
  m.beta_actual = AxisFromYaml(s, "beta_actual", m.beta_actual);

  const config::Section cmd = s.Child("command");
  cmd.RejectUnknownKeys({"address", "codes"});
  m.command = U16(cmd, "address", m.command);
  const config::Section codes = cmd.Child("codes");
  codes.RejectUnknownKeys({"enable", "disable", "move", "stop", "estop_reset", "home", "fault_reset"});
  m.commands.enable = U16(codes, "enable", m.commands.enable);
  m.commands.disable = U16(codes, "disable", m.commands.disable);
  m.commands.move = U16(codes, "move", m.commands.move);
  m.commands.stop = U16(codes, "stop", m.commands.stop);
  m.commands.estop_reset = U16(codes, "estop_reset", m.commands.estop_reset);
  m.commands.home = U16(codes, "home", m.commands.home);
  m.commands.fault_reset = U16(codes, "fault_reset", m.commands.fault_reset);

  const config::Section st = s.Child("status");
  st.RejectUnknownKeys({"address", "bits"});
  m.status = U16(st, "address", m.status);
  m.status_bits = StatusBits::FromYaml(st.Child("bits"), m.status_bits);

  const config::Section fc = s.Child("fault_code");
  fc.RejectUnknownKeys({"address"});
  m.fault_code = U16(fc, "address", m.fault_code);

  if (Status v = m.Validate(); !v) s.Fail("", v.error().message);
  return m;
}

double AngleErrorDeg(double actual_deg, double target_deg) {
  double d = std::fmod(actual_deg - target_deg, 360.0);
  if (d >= 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return d;
}

}  // namespace standcal::drivers
