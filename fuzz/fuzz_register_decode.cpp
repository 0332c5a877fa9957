// libFuzzer target: Modbus register decoding (drivers/register_map.hpp).
//
// For a fuzzer-chosen register description (every type and word order, scale
// and offset) and fuzzer-chosen register contents:
//  - DecodeAngle reads exactly Words() registers (exactly-sized heap buffers,
//    so ASan reports any over-read) and never hits UB;
//  - the big/little word orders are each other's mirror image;
//  - registers -> degrees -> registers is exact for integer types when offset
//    is 0, and for float32 with scale 1, offset 0;
//  - degrees -> registers -> degrees is within half a count (plus float32's
//    rounding) whenever EncodeAngle accepts; when it refuses, the value really
//    does not fit (or is not finite) and nothing was written;
//  - ScaleProblem/OffsetProblem (and so RegisterMap::Validate) accept exactly
//    1e-3 <= |scale| <= 1e9 and |offset| <= 360; with such a register every
//    finite register value decodes to a finite angle, and the read-back check
//    holds for every accepted scale (it used to be limited to 1e-3..1e9 while
//    Validate accepted any finite non-zero scale);
//  - DecodeStatus sets exactly the configured bits; AngleErrorDeg stays in
//    [-180, 180); RegisterMap::Validate never misbehaves on random maps and
//    never accepts a map with an out-of-bounds scale or offset.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "standcal/drivers/register_map.hpp"

using namespace standcal::drivers;
using standcal::Status;

namespace {

#define CHECK(cond)                \
  do {                             \
    if (!(cond)) __builtin_trap(); \
  } while (0)

constexpr RegType kTypes[] = {RegType::kInt16, RegType::kUint16, RegType::kInt32, RegType::kUint32, RegType::kFloat32};

double PickDouble(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 4)) {
    case 0:
      return in.ConsumeFloatingPoint<double>();  // anything, incl. huge and tiny
    case 1:
      return in.ConsumeFloatingPointInRange<double>(-1e6, 1e6);
    case 2:
      return static_cast<double>(in.ConsumeIntegral<int32_t>());
    case 3: {  // special values, and the scale/offset bounds and their neighbours
      constexpr double v[] = {0.0,
                              -0.0,
                              1.0,
                              -1.0,
                              10000.0,
                              1e-300,
                              1e300,
                              1e-3,
                              -1e-3,
                              0.99999e-3,
                              1e9,
                              -1e9,
                              1.00001e9,
                              360.0,
                              -360.0,
                              360.00001,
                              std::numeric_limits<double>::denorm_min(),
                              std::numeric_limits<double>::max(),
                              std::numeric_limits<double>::infinity(),
                              -std::numeric_limits<double>::infinity(),
                              std::numeric_limits<double>::quiet_NaN()};
      return v[in.ConsumeIntegralInRange<size_t>(0, std::size(v) - 1)];
    }
    default: {
      uint64_t bits = in.ConsumeIntegral<uint64_t>();
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
  }
}

double RangeMin(RegType t) {
  switch (t) {
    case RegType::kInt16:
      return -32768;
    case RegType::kUint16:
      return 0;
    case RegType::kInt32:
      return -2147483648.0;
    case RegType::kUint32:
      return 0;
    case RegType::kFloat32:
      return -static_cast<double>(std::numeric_limits<float>::max());
  }
  return 0;
}
double RangeMax(RegType t) {
  switch (t) {
    case RegType::kInt16:
      return 32767;
    case RegType::kUint16:
      return 65535;
    case RegType::kInt32:
      return 2147483647.0;
    case RegType::kUint32:
      return 4294967295.0;
    case RegType::kFloat32:
      return std::numeric_limits<float>::max();
  }
  return 0;
}

// The raw register value as the documented formats define it (independent of the code under test).
double RawValue(const std::vector<uint16_t>& r, const AxisRegister& reg) {
  if (reg.Words() == 1) return reg.type == RegType::kInt16 ? static_cast<double>(static_cast<int16_t>(r[0])) : r[0];
  const uint16_t hi = reg.word_order == WordOrder::kBig ? r[0] : r[1];
  const uint16_t lo = reg.word_order == WordOrder::kBig ? r[1] : r[0];
  const uint32_t u = (static_cast<uint32_t>(hi) << 16) | lo;
  if (reg.type == RegType::kUint32) return u;
  if (reg.type == RegType::kInt32) return static_cast<double>(static_cast<int32_t>(u));
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

bool Same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void FuzzAxis(FuzzedDataProvider& in) {
  AxisRegister reg;
  reg.address = in.ConsumeIntegral<uint16_t>();
  reg.type = kTypes[in.ConsumeIntegralInRange<size_t>(0, std::size(kTypes) - 1)];
  reg.word_order = in.ConsumeBool() ? WordOrder::kBig : WordOrder::kLittle;
  // Only register descriptions that RegisterMap::Validate accepts. The
  // bounds are checked against an independent statement of them first: a
  // scale outside 1e-3 <= |scale| <= 1e9 (or non-finite) or an offset beyond
  // ±360° must be refused, anything inside accepted.
  reg.scale = PickDouble(in);
  const double smag = std::fabs(reg.scale);
  const bool scale_ok = std::isfinite(reg.scale) && smag >= 1e-3 && smag <= 1e9;
  CHECK(ScaleProblem(reg.scale).empty() == scale_ok);
  if (!scale_ok) reg.scale = 10000;
  reg.offset = in.ConsumeBool() ? 0.0 : PickDouble(in);
  const bool offset_ok = std::isfinite(reg.offset) && std::fabs(reg.offset) <= 360;
  CHECK(OffsetProblem(reg.offset).empty() == offset_ok);
  if (!offset_ok) reg.offset = 0;
  const size_t words = static_cast<size_t>(reg.Words());
  CHECK(words == 1 || words == 2);

  // --- registers -> degrees
  std::vector<uint16_t> regs(words);
  for (auto& w : regs) w = in.ConsumeIntegral<uint16_t>();
  const double deg = DecodeAngle(regs.data(), reg);
  const double raw = RawValue(regs, reg);
  CHECK(Same(deg, raw / reg.scale + reg.offset));
  // With an accepted scale and offset every finite register value is a
  // finite angle (float32 registers may hold inf/NaN bit patterns; the
  // turntable driver refuses those readings).
  if (std::isfinite(raw)) CHECK(std::isfinite(deg));
  if (std::isfinite(deg)) CHECK(std::isfinite(AngleErrorDeg(deg, 0.0)));
  if (words == 2) {  // the other word order reads the mirrored registers identically
    AxisRegister other = reg;
    other.word_order = reg.word_order == WordOrder::kBig ? WordOrder::kLittle : WordOrder::kBig;
    std::vector<uint16_t> swapped = {regs[1], regs[0]};
    CHECK(Same(DecodeAngle(swapped.data(), other), deg));
  }

  // --- ... -> registers again
  const double mag = std::fabs(reg.scale);
  const bool moderate = true;  // every accepted scale now (was: a filter for 1e-3..1e9)
  if (std::isfinite(deg)) {
    std::vector<uint16_t> back(words, 0xBEEF);
    const Status s = EncodeAngle(deg, reg, back.data());
    if (reg.offset == 0 && moderate && reg.type != RegType::kFloat32) {
      // raw / scale * scale rounds back to raw for |raw| < 2^32.
      CHECK(s.ok());
      CHECK(back == regs);
    }
    if (reg.type == RegType::kFloat32 && reg.offset == 0 && reg.scale == 1 && s.ok()) {
      const double again = DecodeAngle(back.data(), reg);
      CHECK(again == deg);  // bit patterns may differ only for -0/+0 and NaN
    }
  }

  // --- degrees -> registers -> degrees
  const double want = PickDouble(in);
  std::vector<uint16_t> out(words);
  for (auto& w : out) w = 0xA5A5;
  const std::vector<uint16_t> untouched = out;
  const Status s = EncodeAngle(want, reg, out.data());
  if (!std::isfinite(want)) {
    CHECK(!s.ok());
  }
  const double value = (want - reg.offset) * reg.scale;
  const double target = reg.type == RegType::kFloat32 ? value : std::round(value);
  const bool fits = std::isfinite(want) && target >= RangeMin(reg.type) && target <= RangeMax(reg.type);
  CHECK(s.ok() == fits);
  if (!s.ok()) {
    CHECK(out == untouched);
    CHECK(!s.error().message.empty());
    return;
  }
  const double got = DecodeAngle(out.data(), reg);
  // Read back close to the request. Before the scale bounds an accepted
  // scale such as 1e-310 counts/degree overflowed to inf on the way back; now
  // every accepted register must read back (requests up to 1e12 degrees).
  if (moderate && std::fabs(want) < 1e12) {
    CHECK(std::isfinite(got));
    const double tol = (0.5 + std::fabs(value) * 1e-7) / mag + 1e-9 * (std::fabs(want) + std::fabs(reg.offset) + 1);
    CHECK(std::fabs(got - want) <= tol);
  }
  // Stored counts are within half a count (float32: within float rounding) of the request.
  const double stored = RawValue(out, reg);
  const double count_err = std::fabs(stored - value);
  if (reg.type == RegType::kFloat32)
    CHECK(count_err <= std::fabs(value) * 1e-7 + std::numeric_limits<float>::denorm_min());
  else
    CHECK(count_err <= 0.5);
}

void FuzzStatus(FuzzedDataProvider& in) {
  StatusBits b;
  int* fields[] = {&b.enabled, &b.moving, &b.in_position, &b.fault, &b.estop, &b.limit, &b.homed};
  for (int* f : fields) *f = in.ConsumeIntegralInRange<int>(-1, 15);
  const uint16_t raw = in.ConsumeIntegral<uint16_t>();
  const uint16_t code = in.ConsumeIntegral<uint16_t>();
  const TurntableStatus s = DecodeStatus(raw, code, b);
  auto bit = [raw](int n) { return n >= 0 && ((raw >> n) & 1u) != 0; };
  CHECK(s.enabled == bit(b.enabled) && s.moving == bit(b.moving) && s.in_position == bit(b.in_position));
  CHECK(s.fault == bit(b.fault) && s.estop == bit(b.estop) && s.limit == bit(b.limit) && s.homed == bit(b.homed));
  CHECK(s.raw == raw && s.fault_code == code);
  CHECK(FaultCodeText(code) != nullptr && FaultCodeText(code)[0] != '\0');
}

void FuzzMap(FuzzedDataProvider& in) {
  RegisterMap m;
  for (AxisRegister* r : {&m.alpha_target, &m.beta_target, &m.alpha_actual, &m.beta_actual}) {
    r->address = in.ConsumeIntegral<uint16_t>();
    r->type = kTypes[in.ConsumeIntegralInRange<size_t>(0, std::size(kTypes) - 1)];
    r->word_order = in.ConsumeBool() ? WordOrder::kBig : WordOrder::kLittle;
    r->scale = PickDouble(in);
    r->offset = PickDouble(in);
  }
  m.command = in.ConsumeIntegral<uint16_t>();
  m.status = in.ConsumeIntegral<uint16_t>();
  m.fault_code = in.ConsumeIntegral<uint16_t>();
  for (uint16_t* c : {&m.commands.enable, &m.commands.disable, &m.commands.move, &m.commands.stop,
                      &m.commands.estop_reset, &m.commands.home, &m.commands.fault_reset})
    *c = in.ConsumeIntegralInRange<uint16_t>(0, 10);
  for (int* bit : {&m.status_bits.enabled, &m.status_bits.moving, &m.status_bits.in_position, &m.status_bits.fault,
                   &m.status_bits.estop, &m.status_bits.limit, &m.status_bits.homed})
    *bit = in.ConsumeIntegralInRange<int>(-3, 18);
  const standcal::Status valid = m.Validate();
  const std::string why = valid.ok() ? std::string() : valid.error().message;
  bool bounds_ok = true;
  for (const AxisRegister* r : {&m.alpha_target, &m.beta_target, &m.alpha_actual, &m.beta_actual})
    bounds_ok = bounds_ok && std::isfinite(r->scale) && std::fabs(r->scale) >= 1e-3 && std::fabs(r->scale) <= 1e9 &&
                std::isfinite(r->offset) && std::fabs(r->offset) <= 360;
  if (!bounds_ok) CHECK(!why.empty());  // an out-of-bounds scale/offset is never accepted
  if (!why.empty()) return;
  // An accepted map: scales and offsets within bounds, bits in range, no overlaps.
  for (const AxisRegister* r : {&m.alpha_target, &m.beta_target, &m.alpha_actual, &m.beta_actual}) {
    CHECK(std::fabs(r->scale) >= 1e-3 && std::fabs(r->scale) <= 1e9 && std::fabs(r->offset) <= 360);
    CHECK(static_cast<uint32_t>(r->address) + static_cast<uint32_t>(r->Words()) - 1 <= 65535);
  }
  CHECK(m.status_bits.moving >= 0 && m.status_bits.moving <= 15);
  DecodeStatus(in.ConsumeIntegral<uint16_t>(), 0, m.status_bits);
}

void FuzzAngleError(FuzzedDataProvider& in) {
  const double a = PickDouble(in), t = PickDouble(in);
  const double d = AngleErrorDeg(a, t);
  if (std::isfinite(a - t)) {
    CHECK(d >= -180.0 && d < 180.0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  for (int i = 0; i < 8 && in.remaining_bytes() > 0; ++i) {
    switch (in.ConsumeIntegralInRange<int>(0, 5)) {
      case 0:
      case 1:
      case 2:
        FuzzAxis(in);
        break;
      case 3:
        FuzzStatus(in);
        break;
      case 4:
        FuzzMap(in);
        break;
      case 5:
        FuzzAngleError(in);
        break;
    }
  }
  return 0;
}
