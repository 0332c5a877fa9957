#include "standcal/drivers/serial_block.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "standcal/config/section.hpp"

namespace standcal::drivers {

const char* ToString(BlockUnit unit) {
  switch (unit) {
    case BlockUnit::kMetresPerSecond2:
      return "m/s2";
    case BlockUnit::kG:
      return "g";
    case BlockUnit::kCounts:
      return "counts";
  }
  return "?";
}

Status BlockOptions::Validate() const {
  if (serial.device.empty())
    return InvalidArgument("block.serial.device is required (a tty path or usb:VID:PID[:SERIAL])");
  if (Status v = serial.Validate(); !v) return InvalidArgument("block.serial: " + v.error().message);
  if (IsUsbSpec(serial.device)) {
    auto m = ParseUsbMatch(serial.device);
    if (!m.ok()) return InvalidArgument("block.serial.device: " + m.error().message);
  }
  if (!std::isfinite(scale) || scale == 0) return InvalidArgument("block.scale must be a finite non-zero number");
  if (unit == BlockUnit::kCounts && scale != 1)
    return InvalidArgument("block.scale must be 1 when block.unit is counts");
  if (!(sample_rate_hz > 0)) return InvalidArgument("block.sample_rate_hz must be > 0");
  if (Status v = format.Validate(); !v)
    return InvalidArgument("block.format (" + format.source + "): " + v.error().message);
  if (max_read_bytes < format.MaxFrameBytes())
    return InvalidArgument("block.max_read_bytes must be >= " + std::to_string(format.MaxFrameBytes()) +
                           " (the longest frame of block.format " + format.name + ")");
  if (!(gap_confirm_s > 0)) return InvalidArgument("block.gap_confirm_s must be > 0");
  if (!(buffer_s > 0)) return InvalidArgument("block.buffer_s must be > 0");
  if (!(time_scale > 0)) return InvalidArgument("block time_scale must be > 0");
  return OkStatus();
}

BlockOptions BlockOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys(
      {"serial", "scale", "unit", "sample_rate_hz", "max_read_bytes", "format", "gap_confirm_s", "buffer_s"});
  BlockOptions o;
  SerialFromYaml(s.Child("serial"), o.serial, o.transport);
  const std::string unit = s.Choice("unit", {"m/s2", "g", "counts"}, "m/s2");
  o.unit = unit == "g" ? BlockUnit::kG : unit == "counts" ? BlockUnit::kCounts : BlockUnit::kMetresPerSecond2;
  o.scale = s.Number("scale", o.unit == BlockUnit::kCounts ? 1.0 : 1e-6);
  if (o.scale == 0) s.Fail("scale", "expected a non-zero number (unit per count)");
  if (o.unit == BlockUnit::kCounts && o.scale != 1) s.Fail("scale", "must be 1 (or omitted) when unit is counts");
  o.sample_rate_hz = s.Number("sample_rate_hz", 100, 0.001, 1e6);
  o.format = BlockFormat::FromConfig(s, "format");
  const long longest = static_cast<long>(o.format.MaxFrameBytes());
  o.max_read_bytes = static_cast<size_t>(s.Integer("max_read_bytes", std::max(65536L, longest), longest, 1 << 24));
  o.gap_confirm_s = s.Number("gap_confirm_s", o.gap_confirm_s, 0.01, 60);
  o.buffer_s = s.Number("buffer_s", o.buffer_s, 0.1, 600);
  return o;
}

size_t BlockOptions::BufferSamples() const {
  const double n = std::ceil(buffer_s * sample_rate_hz * time_scale);
  return static_cast<size_t>(std::clamp(n, 1024.0, 1e8));
}

SerialBlock::SerialBlock(BlockOptions options)
    : SerialBlock(options, MakeTransport(options.transport, options.serial)) {}

SerialBlock::SerialBlock(BlockOptions options, std::unique_ptr<ByteTransport> transport)
    : options_(std::move(options)),
      transport_(std::move(transport)),
      parser_(options_.format, options_.sample_rate_hz * options_.time_scale, options_.gap_confirm_s) {}

void SerialBlock::RecordError(const Error& e) {
  std::lock_guard lock(stats_mutex_);
  ++stats_.io_errors;
  stats_.last_error = std::string(ToString(e.code)) + ": " + e.message;
}

Status SerialBlock::Open() {
  if (Status v = options_.Validate(); !v) {
    Error e = v.error();
    RecordError(e);
    return e;
  }
  if (!transport_) return MakeError(Error::Code::kInternal, "no transport");
  Status s = transport_->Open();
  if (!s.ok()) {
    RecordError(s.error());
    return s;
  }
  // Keep the last counter across a re-open: frames lost while the port was
  // gone show up as samples_missing.
  parser_.Reset(false);
  if (opened_before_) {
    std::lock_guard lock(stats_mutex_);
    ++stats_.reconnects;
  }
  opened_before_ = true;
  return OkStatus();
}

void SerialBlock::Close() {
  if (transport_) transport_->Close();
  parser_.Reset(false);
}

Status SerialBlock::Poll(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) {
  if (!IsOpen()) return MakeError(Error::Code::kNotConnected, "block " + Describe() + " is not open");
  buf_.resize(std::min<size_t>(4096, options_.max_read_bytes));
  size_t total = 0;
  std::chrono::milliseconds wait = timeout;
  Status status = OkStatus();
  while (total < options_.max_read_bytes) {
    auto r = transport_->Read(buf_.data(), std::min(buf_.size(), options_.max_read_bytes - total), wait);
    if (!r.ok()) {
      RecordError(r.error());
      status = r.error();
      break;
    }
    if (*r == 0) break;
    total += *r;
    wait = std::chrono::milliseconds(0);  // only the first read waits
    frames_.clear();
    const auto now = std::chrono::steady_clock::now();
    parser_.Feed(buf_.data(), *r, frames_, std::chrono::duration<double>(now.time_since_epoch()).count());
    const double k = options_.unit == BlockUnit::kCounts ? 1.0 : options_.scale;
    for (const auto& f : frames_) {
      BlockSample s;
      s.counter = f.counter;
      for (int i = 0; i < 3; ++i) s.reading[i] = f.counts[i] * k;
      s.temperature_c = f.has_temperature ? f.temperature_c : std::numeric_limits<double>::quiet_NaN();
      s.time = now;
      s.losses = f.losses;
      out.push_back(s);
    }
  }
  {
    std::lock_guard lock(stats_mutex_);
    const auto& p = parser_.stats();
    stats_.frames_ok = p.frames_ok;
    stats_.frames_bad_crc = p.frames_bad_crc;
    stats_.garbage_bytes = p.garbage_bytes;
    stats_.samples_missing = p.samples_missing;
    stats_.counter_gaps = p.counter_gaps;
    stats_.samples_invalid = p.samples_invalid;
    parser_snapshot_ = p;
  }
  return status;
}

void SerialBlock::Flush() {
  if (IsOpen()) {
    if (auto s = transport_->Flush(); !s.ok()) RecordError(s.error());
  }
  // A deliberate discard: the next frame starts a new counter sequence, so the
  // discarded frames are not reported as missing.
  parser_.Reset(true);
}

StreamStats SerialBlock::Stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

ParserStats SerialBlock::parser_stats() const {
  std::lock_guard lock(stats_mutex_);
  return parser_snapshot_;
}

std::string SerialBlock::Describe() const {
  std::string d = transport_ ? transport_->Describe() : "serial (no transport)";
  if (options_.format.name != "standcal-22") d += ", format " + options_.format.name;
  return d;
}

}  // namespace standcal::drivers
