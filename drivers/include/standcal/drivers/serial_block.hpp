#pragma once
// SerialBlock: the accelerometer block over a serial line (docs/protocols.md §2).
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/block_format.hpp"
#include "standcal/drivers/block_options.hpp"
#include "standcal/drivers/serial_transport.hpp"
#include "standcal/drivers/stream_parser.hpp"

namespace standcal::drivers {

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
