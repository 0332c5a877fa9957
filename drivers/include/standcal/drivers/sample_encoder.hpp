#pragma once
// Writes samples in a block stream description's format: the simulator's
// side of StreamParser (and the round-trip tests'). Pure.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/checksum.hpp"

namespace standcal::drivers {

struct SampleValues {
  uint64_t counter = 0;            // taken modulo 2^counter_bits
  std::array<double, 3> counts{};  // the parser's counts: raw = (counts - offset) / scale, rounded for integers
  double temperature_c = 0;
  uint64_t status = 0;  // raw status field (set the validity bits for a valid sample)
};

// "" if EncodeSample can write the description, else why not (a line format
// given by a regex has no writing rule; a length-prefixed frame whose
// length.min cannot be expressed by the length field).
std::string EncodeProblem(const BlockFormat& format);

class SampleEncoder {
 public:
  explicit SampleEncoder(BlockFormat format);
  // Appends one frame or line. Values outside a field's range are clamped to
  // it (as a converter saturates).
  void Encode(const SampleValues& v, std::vector<uint8_t>& out) const;
  // Changes one byte of the frame or line just written (`size` bytes at
  // `frame`) so that the parser's integrity check fails: a stored checksum
  // byte or digit. Without a checksum the change cannot be detected and a
  // value changes instead (the simulator's corrupt_frames knob).
  void Corrupt(uint8_t* frame, size_t size) const;
  const BlockFormat& format() const { return f_; }

 private:
  BlockFormat f_;
  Checksum checksum_;
};

// Writes raw (already scaled) into FieldBytes(type) bytes at p.
void EncodeField(double raw, FieldType type, ByteOrder order, uint8_t* p);
void EncodeUnsigned(uint64_t v, size_t bytes, ByteOrder order, uint8_t* p);

}  // namespace standcal::drivers
