// Block stream descriptions (block.format): the shipped files load, the
// standcal-22 file equals the built-in default, and bad descriptions are
// refused at load naming file, key and what is allowed.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "standcal/config/section.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/drivers/serial_block.hpp"

using namespace standcal;
using namespace standcal::drivers;

namespace {
const std::string kDevices = STANDCAL_DEVICES_DIR;

BlockFormat Load(const std::string& yaml) {
  return BlockFormat::FromYaml(config::Section::LoadString(yaml, "desc.yaml"));
}
// The error message of loading `yaml` (empty if it loads).
std::string LoadError(const std::string& yaml) {
  try {
    Load(yaml);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}
const char* kBinary = R"(kind: block-stream
name: t
encoding: binary
sync: [0xA5, 0x5A]
size: 16
fields:
  counter: {at: 2, type: uint16}
  a1: {at: 4, type: int24}
  a2: {at: 7, type: int24}
  a3: {at: 10, type: int24}
checksum: {type: crc, preset: CRC-16/MODBUS, at: 13, from: 2, to: 13}
)";
std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}
}  // namespace

TEST_CASE("the shipped standcal-22 description equals the built-in default frame", "[block_format]") {
  const BlockFormat file = BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/block-standcal-22.yaml"));
  BlockFormat builtin = BlockFormat::Standard22();
  CHECK(file.source == kDevices + "/block-standcal-22.yaml");
  builtin.source = file.source;
  CHECK(file == builtin);
  CHECK(builtin.Validate().empty());
  CHECK(builtin.MaxFrameBytes() == 22);
  CHECK_THAT(builtin.Describe(), Catch::Contains("22-byte frames, sync A5 5A, CRC-16/CCITT-FALSE, 32-bit counter"));
}

TEST_CASE("every shipped block description loads and can be written", "[block_format]") {
  for (const char* f : {"block-standcal-22.yaml", "block-binary24-crc16modbus.yaml", "block-ascii-nmea-mg.yaml"}) {
    INFO(f);
    const BlockFormat b = BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/" + f));
    CHECK(b.Validate().empty());
    CHECK(EncodeProblem(b).empty());
  }
  const BlockFormat a = BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/block-ascii-nmea-mg.yaml"));
  CHECK_FALSE(a.HasCounter());
  CHECK(a.encoding == BlockFormat::Encoding::kLines);
  const BlockFormat m = BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/block-binary24-crc16modbus.yaml"));
  CHECK(m.counter_bits == 16);
  CHECK(m.length.present);
  CHECK(m.MaxFrameBytes() == 64);
  CHECK(m.checksum.spec.Describe() == "CRC-16/MODBUS");
}

TEST_CASE("block.format: default, built-in name, file relative to the config, inline", "[block_format]") {
  const std::string dir = std::string("/tmp/standcal-bf-") + std::to_string(::getpid());
  REQUIRE(std::system(("mkdir -p " + dir + "/devices").c_str()) == 0);
  std::ofstream(dir + "/devices/b.yaml") << kBinary;
  std::ofstream(dir + "/cfg.yaml") << "block:\n  serial: {device: /dev/null}\n  format: devices/b.yaml\n";
  const auto root = config::Section::LoadFile(dir + "/cfg.yaml");
  const BlockOptions o = BlockOptions::FromYaml(root.Child("block"));
  CHECK(o.format.name == "t");
  CHECK(o.format.source == dir + "/devices/b.yaml");
  CHECK(o.format.MaxFrameBytes() == 16);

  auto block = [](const std::string& fmt) {
    return BlockOptions::FromYaml(
        config::Section::LoadString("block:\n  serial: {device: /dev/null}\n" + fmt, "c.yaml").Child("block"));
  };
  CHECK(block("").format == BlockFormat::Standard22());
  CHECK(block("  format: standcal-22\n").format == BlockFormat::Standard22());
  const std::string inline_fmt = "  format: {name: i, encoding: lines, fields: {a1: 1, a2: 2, a3: 3}}\n";
  CHECK(block(inline_fmt).format.encoding == BlockFormat::Encoding::kLines);
  // Errors name the config key and carry the description's own file and key.
  try {
    block("  format: devices/none.yaml\n");
    FAIL("loaded a missing file");
  } catch (const config::ConfigError& e) {
    CHECK(e.file() == "c.yaml");
    CHECK(e.key() == "block.format");
    CHECK_THAT(e.what(), Catch::Contains("does not exist"));
  }
  std::ofstream(dir + "/devices/bad.yaml") << Replace(kBinary, "size: 16", "size: 12");
  std::ofstream(dir + "/cfg2.yaml") << "block:\n  serial: {device: /dev/null}\n  format: devices/bad.yaml\n";
  try {
    BlockOptions::FromYaml(config::Section::LoadFile(dir + "/cfg2.yaml").Child("block"));
    FAIL("loaded a bad description");
  } catch (const config::ConfigError& e) {
    CHECK(e.key() == "block.format");
    CHECK_THAT(e.what(), Catch::Contains(dir + "/devices/bad.yaml: key '(top level)'") &&
                             Catch::Contains("ends past the 12-byte frame"));
  }
  std::ofstream(dir + "/devices/tt.yaml") << "kind: turntable-command-set\nname: x\n";
  try {
    block("  format: " + dir + "/devices/tt.yaml\n");
    FAIL("took a turntable description for a block");
  } catch (const config::ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("key 'kind'") && Catch::Contains("expected 'block-stream'"));
  }
  std::system(("rm -rf " + dir).c_str());
}

TEST_CASE("bad block descriptions are refused with what is allowed", "[block_format]") {
  CHECK(LoadError(kBinary).empty());
  CHECK_THAT(LoadError(Replace(kBinary, "a2: {at: 7", "a2: {at: 6")),
             Catch::Contains("fields.a1 (bytes 4-6) and fields.a2 (bytes 6-8) overlap"));
  CHECK_THAT(LoadError(Replace(kBinary, "size: 16", "size: 14")),
             Catch::Contains("checksum.at puts the checksum outside a 14-byte frame"));
  CHECK_THAT(LoadError(Replace(kBinary, "size: 16", "size: 10")), Catch::Contains("ends past the 10-byte frame"));
  CHECK_THAT(LoadError(Replace(kBinary, "at: 13, from: 2, to: 13", "at: 12, from: 2, to: 14")),
             Catch::Contains("covers its own bytes"));
  CHECK_THAT(LoadError(Replace(kBinary, "at: 13, from", "at: 1, from")), Catch::Contains("overlap"));
  CHECK_THAT(LoadError(Replace(kBinary, "counter: {at: 2, type: uint16}", "counter: {at: 2, type: int16}")),
             Catch::Contains("fields.counter.type") && Catch::Contains("uint16"));
  CHECK_THAT(LoadError(std::string(kBinary) + "counter_bits: 20\n"), Catch::Contains("counter_bits must be 1..16"));
  CHECK_THAT(LoadError(Replace(kBinary, "preset: CRC-16/MODBUS", "preset: CRC-16/FOO")),
             Catch::Contains("key 'checksum.preset'") && Catch::Contains("CRC-16/MODBUS"));
  CHECK_THAT(LoadError(Replace(kBinary, "  a3: {at: 10, type: int24}\n", "")),
             Catch::Contains("key 'fields.a3'") && Catch::Contains("required"));
  CHECK_THAT(LoadError(Replace(kBinary, "size: 16", "size: 16\nlength: {at: 2, type: uint8, min: 16, max: 20}")),
             Catch::Contains("exactly one"));
  CHECK_THAT(LoadError(Replace(kBinary, "sync: [0xA5, 0x5A]", "sync: [0xA5, 300]")), Catch::Contains("0..255"));
  CHECK_THAT(LoadError(std::string(kBinary) + "valid: {mask: 1}\n"), Catch::Contains("needs a status field"));
  CHECK_THAT(LoadError(Replace(kBinary, "encoding: binary", "encoding: morse")), Catch::Contains("binary | lines"));
  CHECK_THAT(LoadError(std::string(kBinary) + "colour: red\n"), Catch::Contains("key 'colour': unknown key"));
  // Lines.
  const std::string lines = "name: l\nencoding: lines\nfields: {a1: 1, a2: 2, a3: 3}\n";
  CHECK(LoadError(lines).empty());
  CHECK_THAT(LoadError(Replace(lines, "a3: 3", "a3: 2")), Catch::Contains("both column 2"));
  CHECK_THAT(LoadError(lines + "columns: 2\n"), Catch::Contains("a line has only 2 columns"));
  CHECK_THAT(LoadError(lines + "regex: '([0-9]+),([0-9]+'\n"), Catch::Contains("regex"));
  CHECK_THAT(LoadError(lines + "regex: '([0-9]+),([0-9]+)'\n"),
             Catch::Contains("regex has 2 capture groups but a field uses column 3"));
  CHECK_THAT(LoadError(lines + "delimiter: \"\\n\"\n"), Catch::Contains("terminator"));
}

TEST_CASE("BlockOptions checks max_read_bytes against the longest frame", "[block_format]") {
  const std::string base =
      "block:\n  serial: {device: /dev/null}\n  format: " + kDevices + "/block-binary24-crc16modbus.yaml\n";
  CHECK(BlockOptions::FromYaml(config::Section::LoadString(base, "c.yaml").Child("block")).max_read_bytes == 65536);
  try {
    BlockOptions::FromYaml(config::Section::LoadString(base + "  max_read_bytes: 40\n", "c.yaml").Child("block"));
    FAIL("accepted max_read_bytes below the longest frame");
  } catch (const config::ConfigError& e) {
    CHECK(e.key() == "block.max_read_bytes");
    CHECK_THAT(e.what(), Catch::Contains("[64,"));
  }
}
