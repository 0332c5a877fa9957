#pragma once
// A block stream description (`block.format:`, docs/protocols.md §4): how an
// accelerometer block puts its samples on the wire — binary frames (sync
// bytes, typed fields, counter, validity bits, checksum; fixed or
// length-prefixed) or ASCII lines (delimiter or regex columns, optional
// checksum). Pure data, loaded and checked at start-up; StreamParser reads
// it, EncodeSample writes it (the simulator serves any description).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/drivers/checksum.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

enum class FieldType { kInt8, kUint8, kInt16, kUint16, kInt24, kUint24, kInt32, kUint32, kFloat32, kFloat64 };
enum class ByteOrder { kLittle, kBig };
const char* ToString(FieldType t);  // "int16", ...
size_t FieldBytes(FieldType t);
bool IsFloat(FieldType t);
bool IsSigned(FieldType t);
// The values a field of type `t` can hold (floats: their finite range).
void FieldRange(FieldType t, double& lo, double& hi);

// The values a sample carries. The three accelerometer channels are required.
enum class SampleField { kA1, kA2, kA3, kTemperature, kCounter, kStatus };
inline constexpr size_t kSampleFields = 6;
const char* ToString(SampleField f);  // "a1", "a2", "a3", "temperature", "counter", "status"

// Binary: `offset` bytes from the frame start. Lines: `column` (1 = first).
// value = raw * scale + offset_value: counts for a1..a3 (block.scale makes
// them physical), degrees Celsius for the temperature; counter and status are
// taken raw (scale 1, offset 0).
struct FieldSpec {
  bool present = false;
  size_t offset = 0;  // binary
  FieldType type = FieldType::kInt32;
  ByteOrder order = ByteOrder::kLittle;
  int column = 0;  // lines
  double scale = 1;
  double offset_value = 0;
  bool operator==(const FieldSpec&) const = default;
};

// A length-prefixed binary frame: total size = value * unit + adds.
struct LengthSpec {
  bool present = false;
  size_t offset = 0;
  FieldType type = FieldType::kUint8;
  ByteOrder order = ByteOrder::kLittle;
  long unit = 1;
  long adds = 0;
  bool operator==(const LengthSpec&) const = default;
};

// Binary frames: where the checksum is stored and which bytes it covers.
// Positions < 0 count from the frame's end (-2 = the last two bytes), so one
// description serves every length of a length-prefixed frame.
struct FrameChecksum {
  ChecksumSpec spec;
  long at = 0;    // first byte of the stored checksum
  long from = 0;  // covered bytes [from, to)
  long to = 0;
  ByteOrder order = ByteOrder::kLittle;
  bool operator==(const FrameChecksum&) const = default;
};

// Lines: a checksum after `separator`, as `digits` hex digits, over the
// line's bytes [from, separator) (NMEA 0183 style: xor8, from 1, "*").
struct LineChecksum {
  ChecksumSpec spec;
  std::string separator = "*";
  size_t from = 0;
  bool operator==(const LineChecksum&) const = default;
};

// A sample whose status field fails (status & mask) == value is dropped and
// counted (samples_invalid).
struct ValiditySpec {
  bool present = false;
  uint64_t mask = 0;
  uint64_t value = 0;
  bool operator==(const ValiditySpec&) const = default;
};

struct BlockFormat {
  enum class Encoding { kBinary, kLines };
  std::string name = "standcal-22";
  std::string source = "built-in";  // the file it came from, for messages
  Encoding encoding = Encoding::kBinary;
  std::array<FieldSpec, kSampleFields> fields{};
  int counter_bits = 0;  // 0: no counter (gaps from arrival timing); else the counter wraps at 2^bits
  ValiditySpec validity;

  // binary
  std::vector<uint8_t> sync;
  size_t size = 0;  // fixed frame size (0 with a length field)
  LengthSpec length;
  size_t min_size = 0, max_size = 0;  // length-prefixed: accepted total sizes
  FrameChecksum checksum;

  // lines
  std::string terminator = "\n";  // a trailing "\r" is stripped as well when this is "\n"
  std::string delimiter = ",";
  std::string regex;   // instead of the delimiter: capture group n is column n
  std::string prefix;  // every line starts with it (not part of column 1)
  int columns = 0;     // exact number of columns, 0: at least the highest used
  size_t max_line = 256;
  LineChecksum line_checksum;
  int decimals = 6;        // writing (simulator): digits after the point
  bool plus_sign = false;  // writing: "+1.5" rather than "1.5"

  bool operator==(const BlockFormat&) const = default;
  const FieldSpec& field(SampleField f) const { return fields[static_cast<size_t>(f)]; }
  FieldSpec& field(SampleField f) { return fields[static_cast<size_t>(f)]; }
  bool HasCounter() const { return counter_bits > 0; }
  // Longest frame or line (with terminator) the parser may have to hold.
  size_t MaxFrameBytes() const;
  // Ok, or the first problem: overlapping fields, a frame shorter than its
  // fields, a checksum outside the frame, a counter wider than its field, ...
  [[nodiscard]] Status Validate() const;
  // The largest |counts| all three accelerometer channels can carry: an
  // integer binary field's range through its scale and offset (the
  // converter's limit, where a saturated ADC reads); infinity when a channel
  // is a float or a line's decimal text (no limit in the format).
  double ChannelLimitCounts() const;
  // One line: "standcal-22 (built-in): binary, 22-byte frames, sync A5 5A, CRC-16/CCITT-FALSE, 32-bit counter".
  std::string Describe() const;

  // Today's frame (docs/protocols.md §2), the default of `block.format`.
  static BlockFormat Standard22();
  // A description mapping (a file's top level or an inline `block.format:`).
  // Throws config::ConfigError naming file, key and what is allowed.
  static BlockFormat FromYaml(const config::Section& section);
  // `block.format`: absent = Standard22(); "standcal-22" (the built-in name);
  // a path to a description file (relative to the config file's folder);
  // or an inline mapping. Errors in a referenced file are reported at `key`
  // with that file's own message.
  static BlockFormat FromConfig(const config::Section& parent, const std::string& key);
};

}  // namespace standcal::drivers
