#pragma once
// The `block:` section of the configuration: what the serial block reader
// (serial_block.hpp) is given. Options only, so that the configuration can be
// held and checked without the reader's implementation (defined with the
// reader, in serial_block.cpp).
#include <cstddef>
#include <string>

#include "standcal/common/result.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/serial_transport.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::drivers {

enum class BlockUnit { kMetresPerSecond2, kG, kCounts };
const char* ToString(BlockUnit unit);  // "m/s2", "g", "counts"

// The `block:` section of the config. Keys (all optional except serial.device):
//   serial: {device, transport: auto|termios|libserialport, baud, parity: N|E|O,
//            data_bits, stop_bits}
//   scale (unit per count), unit: m/s2|g|counts, sample_rate_hz, max_read_bytes,
//   format (a block stream description, docs/protocols.md §4), gap_confirm_s,
//   buffer_s
struct BlockOptions {
  SerialSettings serial;  // serial.device has no default
  TransportKind transport = TransportKind::kAuto;
  double scale = 1e-6;  // physical = counts * scale (1 for unit counts)
  BlockUnit unit = BlockUnit::kMetresPerSecond2;
  double sample_rate_hz = 100;                     // nominal rate, for checks and Describe()
  size_t max_read_bytes = 65536;                   // most bytes one Poll() consumes (bounds its time)
  BlockFormat format = BlockFormat::Standard22();  // how samples are framed on the wire
  // Formats without a counter: a deficit of samples against the nominal rate
  // counts as missing once it has lasted this long (ArrivalGapDetector).
  double gap_confirm_s = 0.5;
  // The host's buffer behind the block's reader thread (BlockReader), in
  // seconds of the stream: how long its consumer may fall behind before the
  // oldest samples are dropped (and counted).
  double buffer_s = 10;
  // Not a config key: sim seconds per wall second of a simulated block (its
  // samples arrive sample_rate_hz * time_scale per wall second). Set by the
  // simulated backend; 1 for hardware.
  double time_scale = 1.0;

  [[nodiscard]] Status Validate() const;  // ok, or what is wrong
  // buffer_s in samples at the wall rate (sample_rate_hz × time_scale), at least 1024.
  size_t BufferSamples() const;
  // `section` is the `block:` mapping (e.g. root.Child("block")). Throws
  // config::ConfigError (file, key, allowed values) at start-up only.
  static BlockOptions FromYaml(const config::Section& section);
};

}  // namespace standcal::drivers
