// Block stream descriptions (block.format): the shipped files load, the
// standcal-22 file equals the built-in default, and bad descriptions are
// refused at load naming file, key and what is allowed.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "standcal/config/section.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/sample_encoder.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/stream_parser.hpp"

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
  CHECK(builtin.Validate().ok());
  CHECK(builtin.MaxFrameBytes() == 22);
  CHECK_THAT(builtin.Describe(), Catch::Contains("22-byte frames, sync A5 5A, CRC-16/CCITT-FALSE, 32-bit counter"));
}

TEST_CASE("every shipped block description loads and can be written", "[block_format]") {
  for (const char* f : {"block-standcal-22.yaml", "block-binary24-crc16modbus.yaml", "block-ascii-nmea-mg.yaml"}) {
    INFO(f);
    const BlockFormat b = BlockFormat::FromYaml(config::Section::LoadFile(kDevices + "/" + f));
    CHECK(b.Validate().ok());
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
             Catch::Contains("checksum.at 13 puts the 2-byte checksum outside a 14-byte frame (size: the total frame "
                             "size, sync and checksum included)"));
  // A length-prefixed frame: the message names the length key that sized it.
  const std::string prefixed = Replace(Replace(kBinary, "size: 16", "length: {at: 16, type: uint8, min: 19, max: 64}"),
                                       "at: 13, from: 2, to: 13", "at: 19, from: 2, to: 13");
  CHECK_THAT(LoadError(prefixed), Catch::Contains("checksum.at 19 puts the 2-byte checksum outside a 19-byte frame "
                                                  "(length.min: the total frame size"));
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

namespace {
// The fenced ```yaml block of docs/protocols.md that holds `marker`, as written.
std::string DocYaml(const std::string& marker) {
  std::ifstream in(std::string(STANDCAL_DOCS_DIR) + "/protocols.md");
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = doc.find(marker);
  REQUIRE(at != std::string::npos);
  const size_t open = doc.rfind("```yaml\n", at), close = doc.find("```", at);
  REQUIRE(open != std::string::npos);
  REQUIRE(close != std::string::npos);
  return doc.substr(open + 8, close - open - 8);
}

// CRC-32 (ISO-HDLC: zlib, Ethernet) bit by bit, written from its definition
// here rather than taken from the drivers: reflected polynomial 0xEDB88320,
// init and final XOR 0xFFFFFFFF.
uint32_t Crc32(const std::vector<uint8_t>& bytes, size_t from, size_t to) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = from; i < to; ++i) {
    crc ^= bytes[i];
    for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc ^ 0xFFFFFFFFu;
}

// The datasheet's frame, byte by byte: 55 AA 3C, the counter little-endian,
// the channels big-endian two's complement, the CRC-32 of bytes 3..18
// little-endian.
std::vector<uint8_t> VendorFrame(uint32_t counter, int32_t x, int32_t y, int32_t z) {
  std::vector<uint8_t> f = {0x55, 0xAA, 0x3C};
  for (int i = 0; i < 4; ++i) f.push_back(uint8_t(counter >> (8 * i)));
  for (int32_t v : {x, y, z}) {
    const auto u = static_cast<uint32_t>(v);
    for (int i = 3; i >= 0; --i) f.push_back(uint8_t(u >> (8 * i)));
  }
  const uint32_t crc = Crc32(f, 3, 19);
  for (int i = 0; i < 4; ++i) f.push_back(uint8_t(crc >> (8 * i)));
  REQUIRE(f.size() == 23);
  return f;
}
}  // namespace

TEST_CASE("the worked example of docs/protocols.md §4 (a 23-byte frame) parses frames built from its datasheet",
          "[block_format]") {
  REQUIRE(Crc32({'1', '2', '3', '4', '5', '6', '7', '8', '9'}, 0, 9) == 0xCBF43926u);  // the catalogue's check value
  const std::string yaml = DocYaml("name: vendor-23");
  const BlockFormat f = Load(yaml);
  CHECK(f.size == 23);
  CHECK(f.field(SampleField::kCounter).order == ByteOrder::kLittle);
  CHECK(f.field(SampleField::kA1).order == ByteOrder::kBig);
  std::vector<uint8_t> stream = {0x3C, 0x00, 0x12};  // the tail of a frame before the first one
  const int32_t values[][3] = {{1000000, -2000000, 981000}, {-1, 0, 2147483647}, {-2147483647 - 1, 65536, -256}};
  for (uint32_t k = 0; k < 3; ++k) {
    const auto frame = VendorFrame(0x01020304u + k, values[k][0], values[k][1], values[k][2]);
    stream.insert(stream.end(), frame.begin(), frame.end());
  }
  auto bad = VendorFrame(0x01020307u, 5, 5, 5);
  bad[10] ^= 0x04;  // a bit error in a2
  stream.insert(stream.end(), bad.begin(), bad.end());
  const auto last = VendorFrame(0x01020308u, 7, 8, 9);
  stream.insert(stream.end(), last.begin(), last.end());
  StreamParser parser(f);
  std::vector<StreamSample> out;
  parser.Feed(stream.data(), stream.size(), out);
  REQUIRE(out.size() == 4);
  for (uint32_t k = 0; k < 3; ++k) {
    CHECK(out[k].counter == 0x01020304u + k);
    for (int c = 0; c < 3; ++c) CHECK(out[k].counts[size_t(c)] == double(values[k][c]));
    CHECK_FALSE(out[k].has_temperature);
  }
  CHECK(out[3].counter == 0x01020308u);
  CHECK(out[3].counts == std::array<double, 3>{7, 8, 9});
  CHECK(parser.stats().frames_bad_crc == 1);
  CHECK(parser.stats().samples_missing == 1);
  CHECK(out[3].losses.bad_frames == 1);
  // byte_order is per field: without the counter's own, the default (big)
  // reads it backwards.
  const BlockFormat wrong = Load(Replace(yaml, ", byte_order: little}   #", "}   #"));
  CHECK(wrong.field(SampleField::kCounter).order == ByteOrder::kBig);
  StreamParser misread(wrong);
  out.clear();
  misread.Feed(stream.data(), stream.size(), out);
  REQUIRE_FALSE(out.empty());
  CHECK(out[0].counter == 0x04030201u);
  // The example's block: section, with the description in devices/ beside it.
  char tmpl[] = "/tmp/standcal-vendor23-XXXXXX";
  const std::string dir = ::mkdtemp(tmpl);
  std::system(("mkdir -p " + dir + "/devices").c_str());
  std::ofstream(dir + "/devices/vendor-23.yaml") << yaml;
  std::ofstream(dir + "/c.yaml") << DocYaml("format: devices/vendor-23.yaml");
  const BlockOptions o = BlockOptions::FromYaml(config::Section::LoadFile(dir + "/c.yaml").Child("block"));
  CHECK(o.format.name == "vendor-23");
  CHECK(o.format.fields == f.fields);
  CHECK(o.unit == BlockUnit::kG);
  CHECK(o.scale == 1.0e-6);
  CHECK(o.sample_rate_hz == 1000);
  std::system(("rm -rf " + dir).c_str());
}
