#pragma once
// Checksums of device frames: a parameterised CRC (the Rocksoft/Williams model:
// width, polynomial, init, reflect in/out, xor-out) and the simple sums, as
// block stream descriptions name them (docs/protocols.md §4). Pure.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/common/result.hpp"

namespace standcal::drivers {

struct ChecksumSpec {
  enum class Kind { kNone, kCrc, kSum8, kSum16, kXor8 };
  Kind kind = Kind::kNone;
  // CRC parameters (kCrc only). width 8..32; poly without its top bit.
  int width = 16;
  uint32_t poly = 0x1021;
  uint32_t init = 0xFFFF;
  bool reflect_in = false;
  bool reflect_out = false;
  uint32_t xor_out = 0;

  // Bytes the checksum occupies in a frame (0 for kNone).
  size_t Bytes() const;
  // "CRC-16 poly 0x1021 init 0xFFFF ...", "sum8", "xor8", "none".
  std::string Describe() const;
  // Ok, or what is wrong (width out of range, a parameter wider than the width).
  [[nodiscard]] Status Validate() const;
  bool operator==(const ChecksumSpec&) const = default;
};

const char* ToString(ChecksumSpec::Kind kind);  // "none", "crc", "sum8", "sum16", "xor8"

// The catalogued CRCs a description may name by `preset:` (parameters from the
// CRC catalogue of Greg Cook, "Catalogue of parametrised CRC algorithms").
// Returns false if `name` is not one of them.
bool CrcPreset(const std::string& name, ChecksumSpec& out);
std::vector<std::string> CrcPresetNames();

// A checksum ready to compute (the CRC's byte table is built once).
class Checksum {
 public:
  Checksum() = default;
  explicit Checksum(const ChecksumSpec& spec);
  uint32_t Compute(const uint8_t* data, size_t size) const;
  const ChecksumSpec& spec() const { return spec_; }

 private:
  ChecksumSpec spec_;
  uint32_t mask_ = 0;
  std::vector<uint32_t> table_;  // 256 entries for kCrc
};

}  // namespace standcal::drivers
