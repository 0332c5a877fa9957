#pragma once
// BlockReader: a reader per device (docs/protocols.md §3, "A reader per
// device"). Its own thread drains one block's stream continuously — samples
// stamped on arrival by the source, into a bounded SampleBuffer with overflow
// accounting — so nothing the consumer does in between (a turntable reply
// that takes a second, a store transaction) lets the kernel's serial buffer
// overflow: 4 KiB last 0.2 s at 1 kHz × 22 bytes, 26 ms at 4 kHz × 40 bytes.
//
// It is an AccelerometerBlock wrapping another (a SerialBlock), so the
// consumer sees the same small interface. No global state: N blocks are N
// readers, each with its thread, buffer and port.
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/sample_buffer.hpp"

namespace standcal::drivers {

class BlockReader final : public AccelerometerBlock {
 public:
  // `capacity`: samples the buffer holds (a few seconds of the stream).
  BlockReader(std::unique_ptr<AccelerometerBlock> source, size_t capacity);
  ~BlockReader() override;
  BlockReader(const BlockReader&) = delete;
  BlockReader& operator=(const BlockReader&) = delete;

  // Opens the source and starts the thread (an open reader is restarted).
  Status Open() override;
  // Stops the thread, then closes the source.
  void Close() override;
  // Moves the buffered samples to `out`, waiting at most `timeout` for one.
  // When the source failed (its port hung up) the samples it delivered before
  // are returned first, then the error, until Close() and Open().
  Status Poll(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) override;
  // Discards what arrived so far (buffered, or in the source's hands); the
  // source's counter sequence goes on, so a later gap is a real loss.
  void Flush() override;
  // The source's counters, plus samples_overflowed (this buffer's).
  StreamStats Stats() const override;
  // The source's description, as of the last Open() (the thread owns the
  // source meanwhile).
  std::string Describe() const override;

  size_t capacity() const { return buffer_.capacity(); }
  size_t high_water() const { return buffer_.high_water(); }
  bool running() const { return thread_.joinable() && !stopped_.load(); }
  // The thread runs at real-time priority (SCHED_FIFO kRealtimePriority):
  // permitted for root or with RLIMIT_RTPRIO, else at normal priority.
  bool realtime() const { return realtime_; }
  static constexpr int kRealtimePriority = 10;

  // How long the thread waits in one read of the source: the longest delay
  // between Close() and the thread ending.
  static constexpr std::chrono::milliseconds kReadWait{20};
  // Reads at most this often: bytes arriving meanwhile wait in the kernel's
  // buffer (4 KiB: 25 ms of the fastest stream, 4 kHz × 40 bytes), so a
  // stream written a frame at a time costs a few hundred wake-ups a second,
  // not one per frame. The samples' arrival stamps are that much coarser,
  // well inside the host allowance the checks use (50 ms).
  static constexpr std::chrono::milliseconds kReadInterval{4};

 private:
  void Run();
  void Stop();

  std::unique_ptr<AccelerometerBlock> source_;
  SampleBuffer buffer_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> stopped_{true};  // the thread has ended (or never started)
  bool realtime_ = false;
  mutable std::mutex mutex_;
  std::optional<Error> error_;  // why the thread ended
  std::string description_;
};

}  // namespace standcal::drivers
