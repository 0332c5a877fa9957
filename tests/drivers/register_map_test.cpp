// Register map: angle decode/encode for every type and word order, status bits, validation.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "standcal/config/section.hpp"
#include "standcal/drivers/register_map.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {
AxisRegister Reg(RegType t, WordOrder w, double scale = 10000, double offset = 0) {
  AxisRegister r;
  r.address = 0;
  r.type = t;
  r.word_order = w;
  r.scale = scale;
  r.offset = offset;
  return r;
}
}  // namespace

TEST_CASE("default map is the documented one", "[register_map]") {
  RegisterMap m;
  CHECK(m.command == 0);
  CHECK(m.status == 1);
  CHECK(m.alpha_target.address == 2);
  CHECK(m.beta_target.address == 4);
  CHECK(m.alpha_actual.address == 6);
  CHECK(m.beta_actual.address == 8);
  CHECK(m.fault_code == 10);
  CHECK(m.alpha_actual.type == RegType::kInt32);
  CHECK(m.alpha_actual.word_order == WordOrder::kBig);
  CHECK(m.alpha_actual.scale == 10000);
  CHECK(m.commands.move == 3);
  CHECK(m.commands.fault_reset == 7);
  CHECK(m.status_bits.homed == 6);
  CHECK(m.Validate().ok());
}

TEST_CASE("int32 big endian: 360 deg is 3,600,000 counts, high word first", "[register_map]") {
  const auto r = Reg(RegType::kInt32, WordOrder::kBig);
  uint16_t w[2];
  REQUIRE(EncodeAngle(360.0, r, w).ok());
  CHECK(w[0] == (3600000u >> 16));
  CHECK(w[1] == (3600000u & 0xFFFF));
  CHECK(DecodeAngle(w, r) == Approx(360.0));
  REQUIRE(EncodeAngle(-12.3456, r, w).ok());
  CHECK(w[0] == 0xFFFE);  // -123456 = 0xFFFE1DC0
  CHECK(w[1] == 0x1DC0);
  CHECK(DecodeAngle(w, r) == Approx(-12.3456).margin(1e-9));
}

TEST_CASE("int32 little word order swaps the words", "[register_map]") {
  const auto big = Reg(RegType::kInt32, WordOrder::kBig);
  const auto little = Reg(RegType::kInt32, WordOrder::kLittle);
  uint16_t b[2], l[2];
  REQUIRE(EncodeAngle(123.4567, big, b).ok());
  REQUIRE(EncodeAngle(123.4567, little, l).ok());
  CHECK(l[0] == b[1]);
  CHECK(l[1] == b[0]);
  CHECK(DecodeAngle(l, little) == Approx(123.4567));
  CHECK(DecodeAngle(b, little) != Approx(123.4567));  // wrong order decodes wrong
}

TEST_CASE("uint32, int16, uint16 and float32 round trip", "[register_map]") {
  uint16_t w[2];
  for (auto order : {WordOrder::kBig, WordOrder::kLittle}) {
    const auto u32 = Reg(RegType::kUint32, order);
    REQUIRE(EncodeAngle(359.9999, u32, w).ok());
    CHECK(DecodeAngle(w, u32) == Approx(359.9999));
    const auto f32 = Reg(RegType::kFloat32, order, 1.0);
    REQUIRE(EncodeAngle(271.125, f32, w).ok());  // exactly representable
    CHECK(DecodeAngle(w, f32) == 271.125);
    float f;
    uint32_t bits = order == WordOrder::kBig ? (uint32_t(w[0]) << 16 | w[1]) : (uint32_t(w[1]) << 16 | w[0]);
    std::memcpy(&f, &bits, 4);
    CHECK(f == 271.125f);
  }
  const auto i16 = Reg(RegType::kInt16, WordOrder::kBig, 100);
  REQUIRE(EncodeAngle(-180.0, i16, w).ok());
  CHECK(w[0] == static_cast<uint16_t>(-18000));
  CHECK(DecodeAngle(w, i16) == Approx(-180.0));
  const auto u16 = Reg(RegType::kUint16, WordOrder::kBig, 100);
  REQUIRE(EncodeAngle(360.0, u16, w).ok());
  CHECK(w[0] == 36000);
  CHECK(DecodeAngle(w, u16) == Approx(360.0));
}

TEST_CASE("scale and offset: degrees = counts / scale + offset", "[register_map]") {
  const auto r = Reg(RegType::kInt32, WordOrder::kBig, 1000, -90);
  uint16_t w[2] = {0, 1000};  // 1000 counts
  CHECK(DecodeAngle(w, r) == Approx(1.0 - 90.0));
  REQUIRE(EncodeAngle(0.0, r, w).ok());
  CHECK(w[1] == 90000 % 65536);
  CHECK(DecodeAngle(w, r) == Approx(0.0).margin(1e-12));
  const auto neg = Reg(RegType::kInt32, WordOrder::kBig, -10000);  // axis counting the other way
  REQUIRE(EncodeAngle(10.0, neg, w).ok());
  CHECK(DecodeAngle(w, neg) == Approx(10.0));
}

TEST_CASE("targets that do not fit the type are errors and write nothing", "[register_map]") {
  uint16_t w[2] = {0xAAAA, 0xBBBB};
  auto s = EncodeAngle(360.0, Reg(RegType::kInt16, WordOrder::kBig, 10000), w);  // 3.6e6 > 32767
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kInvalidArgument);
  CHECK_THAT(s.error().message, Catch::Contains("int16") && Catch::Contains("3600000"));
  CHECK(w[0] == 0xAAAA);
  CHECK_FALSE(EncodeAngle(-1.0, Reg(RegType::kUint32, WordOrder::kBig), w).ok());
  CHECK_FALSE(EncodeAngle(-0.01, Reg(RegType::kUint16, WordOrder::kBig, 100), w).ok());
  CHECK_FALSE(EncodeAngle(400000.0, Reg(RegType::kInt32, WordOrder::kBig), w).ok());  // 4e9 counts
  CHECK(EncodeAngle(214748.3647, Reg(RegType::kInt32, WordOrder::kBig), w).ok());     // INT32_MAX
  CHECK_FALSE(EncodeAngle(214748.3648, Reg(RegType::kInt32, WordOrder::kBig), w).ok());
  CHECK_FALSE(EncodeAngle(1e300, Reg(RegType::kFloat32, WordOrder::kBig), w).ok());
  CHECK_FALSE(EncodeAngle(std::nan(""), Reg(RegType::kFloat32, WordOrder::kBig), w).ok());
}

TEST_CASE("status bits decode", "[register_map]") {
  StatusBits b;
  auto s = DecodeStatus(0b1011010, 2, b);  // moving, fault, estop, homed
  CHECK_FALSE(s.enabled);
  CHECK(s.moving);
  CHECK_FALSE(s.in_position);
  CHECK(s.fault);
  CHECK(s.estop);
  CHECK_FALSE(s.limit);
  CHECK(s.homed);
  CHECK(s.fault_code == 2);
  CHECK(s.raw == 0b1011010);
  b.homed = -1;  // absent
  CHECK_FALSE(DecodeStatus(0xFFFF, 0, b).homed);
}

TEST_CASE("angle error is modulo 360", "[register_map]") {
  CHECK(AngleErrorDeg(360.0, 0.0) == Approx(0.0));
  CHECK(AngleErrorDeg(0.0, 360.0) == Approx(0.0));
  CHECK(AngleErrorDeg(359.999, 0.0) == Approx(-0.001));
  CHECK(AngleErrorDeg(0.0005, 360.0) == Approx(0.0005));
  CHECK(AngleErrorDeg(90.0, 270.0) == Approx(-180.0));
  CHECK(AngleErrorDeg(10.0, 5.0) == Approx(5.0));
}

TEST_CASE("Validate names both overlapping fields", "[register_map]") {
  RegisterMap m;
  m.beta_actual.address = 7;  // 7-8 overlaps alpha_actual 6-7
  const std::string v = m.Validate().error().message;
  CHECK_THAT(v, Catch::Contains("alpha_actual (6-7)") && Catch::Contains("beta_actual (7-8)"));
  m = RegisterMap{};
  m.fault_code = 3;  // inside alpha_target 2-3
  CHECK_THAT(m.Validate().error().message, Catch::Contains("alpha_target") && Catch::Contains("fault_code"));
  m = RegisterMap{};
  m.alpha_actual.type = RegType::kInt16;  // 6 only: no overlap any more with 7
  m.beta_actual.address = 7;
  CHECK(m.Validate().ok());
  m = RegisterMap{};
  m.status_bits.limit = 1;
  CHECK_THAT(m.Validate().error().message, Catch::Contains("moving") && Catch::Contains("limit"));
  m = RegisterMap{};
  m.commands.home = 3;
  CHECK_THAT(m.Validate().error().message, Catch::Contains("move") && Catch::Contains("home"));
  m = RegisterMap{};
  m.beta_actual.address = 65535;
  CHECK_THAT(m.Validate().error().message, Catch::Contains("65535"));
}

// Scales and offsets that are finite and non-zero but absurd used to be
// accepted; a subnormal scale turned a legal register value into ±inf degrees
// (and a NaN angle error that passes every deadband comparison).
TEST_CASE("Validate refuses non-finite, zero, subnormal and absurd scales and offsets", "[register_map]") {
  const double bad_scales[] = {0.0,
                               -0.0,
                               1e-310,
                               -1e-310,
                               1e-4,
                               1e10,
                               -1e12,
                               std::numeric_limits<double>::infinity(),
                               std::numeric_limits<double>::quiet_NaN(),
                               std::numeric_limits<double>::denorm_min()};
  for (double s : bad_scales) {
    INFO("scale " << s);
    RegisterMap m;
    m.beta_actual.scale = s;
    const std::string v = m.Validate().error().message;
    CHECK_THAT(v, Catch::Contains("beta_actual.scale") && Catch::Contains("1e-3 <= |scale| <= 1e9"));
  }
  for (double s : {1e-3, -1e-3, 1.0, -10000.0, 1e9, -1e9, 11930464.7}) {
    INFO("scale " << s);
    RegisterMap m;
    m.alpha_target.scale = s;
    CHECK(m.Validate().ok());
  }
  for (double o :
       {361.0, -400.0, 1e300, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    INFO("offset " << o);
    RegisterMap m;
    m.alpha_actual.offset = o;
    CHECK_THAT(m.Validate().error().message,
               Catch::Contains("alpha_actual.offset") && Catch::Contains("|offset| <= 360"));
  }
  RegisterMap m;
  m.alpha_actual.offset = -360;
  CHECK(m.Validate().ok());
}

// Within the allowed range every register value of every type decodes to a
// finite angle: the property the bounds exist for.
TEST_CASE("at the scale bounds the extreme register values decode to finite angles", "[register_map]") {
  const uint16_t extremes[][2] = {
      {0xFFFF, 0xFFFF}, {0x7FFF, 0xFFFF}, {0x8000, 0x0000}, {0x7F7F, 0xFFFF}, {0xFF7F, 0xFFFF}};
  for (RegType t : {RegType::kInt16, RegType::kUint16, RegType::kInt32, RegType::kUint32, RegType::kFloat32})
    for (double s : {kMinAngleScale, -kMinAngleScale, kMaxAngleScale})
      for (const auto& r : extremes) {
        const double d = DecodeAngle(r, Reg(t, WordOrder::kBig, s, kMaxAngleOffsetDeg));
        INFO(ToString(t) << " scale " << s << " regs " << r[0] << "," << r[1] << " -> " << d);
        // An all-ones exponent is inf/NaN as float32 (the driver refuses those readings).
        const bool float_nan = t == RegType::kFloat32 && (r[0] & 0x7F80) == 0x7F80;
        if (!float_nan) CHECK(std::isfinite(d));
      }
}

TEST_CASE("turntable.registers: a bad scale or offset is a config error naming the key", "[register_map]") {
  auto load = [](const std::string& yaml) {
    return RegisterMap::FromYaml(config::Section::LoadString(yaml, "t.yaml").Child("registers"));
  };
  try {
    load("registers: {alpha_actual: {scale: 1.0e-310}}");
    FAIL("accepted");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(std::string(e.what()),
               Catch::Contains("registers.alpha_actual.scale") && Catch::Contains("1e-3 <= |scale| <= 1e9"));
  }
  try {
    load("registers: {beta_target: {offset: 3600}}");
    FAIL("accepted");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("registers.beta_target.offset") && Catch::Contains("<= 360"));
  }
  CHECK(load("registers: {alpha_actual: {scale: -11930464.71, offset: -180}}").alpha_actual.scale == -11930464.71);
}
