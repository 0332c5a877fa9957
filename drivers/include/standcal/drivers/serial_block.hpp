#pragma once
// SerialBlock: the accelerometer block over a serial line (docs/protocols.md §2).
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/serial_transport.hpp"
#include "standcal/drivers/stream_parser.hpp"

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

  std::string Validate() const;  // "" or what is wrong
  // buffer_s in samples at the wall rate (sample_rate_hz × time_scale), at least 1024.
  size_t BufferSamples() const;
  // `section` is the `block:` mapping (e.g. root.Child("block")). Throws
  // config::ConfigError (file, key, allowed values) at start-up only.
  static BlockOptions FromYaml(const config::Section& section);
};

class SerialBlock final : public AccelerometerBlock {
 public:
  explicit SerialBlock(BlockOptions options);
  // With an explicit transport (options.serial/transport are then only descriptive).
  SerialBlock(BlockOptions options, std::unique_ptr<ByteTransport> transport);

  Status Open() override;
  void Close() override;
  Status Poll(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) override;
  void Flush() override;
  StreamStats Stats() const override;
  std::string Describe() const override;

  bool IsOpen() const { return transport_ && transport_->IsOpen(); }
  ParserStats parser_stats() const;
  // Samples per second of host time the parser expects (gap detection of
  // formats without a counter).
  double NominalWallRateHz() const { return options_.sample_rate_hz * options_.time_scale; }
  const BlockOptions& options() const { return options_; }

 private:
  void RecordError(const Error& e);

  BlockOptions options_;
  std::unique_ptr<ByteTransport> transport_;
  StreamParser parser_;
  std::vector<uint8_t> buf_;
  std::vector<StreamSample> frames_;
  bool opened_before_ = false;
  mutable std::mutex stats_mutex_;  // Stats() may be called from another thread
  StreamStats stats_;
  ParserStats parser_snapshot_;
};

}  // namespace standcal::drivers
