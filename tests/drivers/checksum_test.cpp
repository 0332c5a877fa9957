// Checksums of block stream descriptions: the catalogued CRCs' check values
// ("123456789"), the parameterised model, the simple sums.
#include <catch2/catch.hpp>

#include <cstring>

#include "standcal/drivers/block_frame.hpp"
#include "standcal/drivers/checksum.hpp"

using namespace standcal::drivers;

namespace {
uint32_t Check(const ChecksumSpec& s) {
  const char* c = "123456789";
  return Checksum(s).Compute(reinterpret_cast<const uint8_t*>(c), 9);
}
ChecksumSpec Preset(const char* name) {
  ChecksumSpec s;
  REQUIRE(CrcPreset(name, s));
  return s;
}
}  // namespace

TEST_CASE("catalogued CRC check values", "[checksum]") {
  CHECK(Check(Preset("CRC-16/CCITT-FALSE")) == 0x29B1);
  CHECK(Check(Preset("CRC-16/MODBUS")) == 0x4B37);
  CHECK(Check(Preset("CRC-16/XMODEM")) == 0x31C3);
  CHECK(Check(Preset("CRC-16/KERMIT")) == 0x2189);
  CHECK(Check(Preset("CRC-8/SMBUS")) == 0xF4);
  CHECK(Check(Preset("CRC-32")) == 0xCBF43926u);
  CHECK(Check(Preset("CRC-32C")) == 0xE3069283u);
  ChecksumSpec unknown;
  CHECK_FALSE(CrcPreset("CRC-16/NOPE", unknown));
}

TEST_CASE("a parameterised CRC equals its preset, refin without refout", "[checksum]") {
  ChecksumSpec s;
  s.kind = ChecksumSpec::Kind::kCrc;
  s.width = 16;
  s.poly = 0x8005;
  s.init = 0xFFFF;
  s.reflect_in = s.reflect_out = true;
  CHECK(s == Preset("CRC-16/MODBUS"));
  CHECK(s.Describe() == "CRC-16/MODBUS");
  // CRC-16/CMS (poly 0x8005, init 0xFFFF, no reflection): catalogue check 0xAEE7.
  s.reflect_in = s.reflect_out = false;
  CHECK(Check(s) == 0xAEE7);
  // CRC-16/GENIBUS (CCITT-FALSE with xorout 0xFFFF): 0xD64E.
  ChecksumSpec g = Preset("CRC-16/CCITT-FALSE");
  g.xor_out = 0xFFFF;
  CHECK(Check(g) == 0xD64E);
  // CRC-24/OPENPGP (width 24, poly 0x864CFB, init 0xB704CE): 0x21CF02.
  ChecksumSpec p;
  p.kind = ChecksumSpec::Kind::kCrc;
  p.width = 24;
  p.poly = 0x864CFB;
  p.init = 0xB704CE;
  CHECK(Check(p) == 0x21CF02);
  CHECK(p.Bytes() == 3);
  CHECK(Crc16CcittFalse(reinterpret_cast<const uint8_t*>("123456789"), 9) == 0x29B1);
}

TEST_CASE("sum8, sum16, xor8 and parameter checks", "[checksum]") {
  const uint8_t b[] = {0xFF, 0x01, 0x80, 0x80};
  ChecksumSpec s;
  s.kind = ChecksumSpec::Kind::kSum8;
  CHECK(Checksum(s).Compute(b, 4) == 0x00);
  s.kind = ChecksumSpec::Kind::kSum16;
  CHECK(Checksum(s).Compute(b, 4) == 0x0200);
  s.kind = ChecksumSpec::Kind::kXor8;
  CHECK(Checksum(s).Compute(b, 4) == 0xFE);
  ChecksumSpec bad;
  bad.kind = ChecksumSpec::Kind::kCrc;
  bad.width = 8;
  bad.init = 0;
  bad.poly = 0x107;
  CHECK_THAT(bad.Validate().error().message, Catch::Contains("fit in 8 bits"));
  bad.poly = 0x06;
  CHECK_THAT(bad.Validate().error().message, Catch::Contains("odd"));
  bad.width = 40;
  CHECK_THAT(bad.Validate().error().message, Catch::Contains("8..32"));
}
