#include "standcal/drivers/block_reader.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>

namespace standcal::drivers {

BlockReader::BlockReader(std::unique_ptr<AccelerometerBlock> source, size_t capacity)
    : source_(std::move(source)), buffer_(capacity), description_(source_->Describe()) {}

BlockReader::~BlockReader() { Close(); }

void BlockReader::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  stop_ = false;
}

Status BlockReader::Open() {
  Stop();
  Status opened = source_->Open();
  {
    std::lock_guard lock(mutex_);
    description_ = source_->Describe();
    error_.reset();
  }
  if (!opened.ok()) return opened;
  buffer_.Open();
  stopped_ = false;
  thread_ = std::thread([this] { Run(); });
  // A reader the host's other work keeps off the CPU for longer than the
  // port's buffer lasts loses bytes (a pty holds 18 KiB: 115 ms of 4 kHz ×
  // 40 bytes). Where permitted (root, or RLIMIT_RTPRIO: LimitRTPRIO= in a
  // systemd unit) it runs at real-time priority; it sleeps between reads, so
  // it never holds a core.
  sched_param p{};
  p.sched_priority = std::clamp(kRealtimePriority, sched_get_priority_min(SCHED_FIFO), sched_get_priority_max(SCHED_FIFO));
  realtime_ = pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &p) == 0;
  return OkStatus();
}

void BlockReader::Close() {
  Stop();
  source_->Close();
}

void BlockReader::Run() {
  // Named for ps/top: one reader per block.
  pthread_setname_np(pthread_self(), "block-reader");
  std::vector<BlockSample> batch;
  while (!stop_) {
    const auto started = std::chrono::steady_clock::now();
    Status polled = source_->Poll(batch, kReadWait);
    if (!batch.empty()) buffer_.Push(batch);
    if (!polled.ok()) {
      std::lock_guard lock(mutex_);
      error_ = polled.error();
      break;
    }
    // Also when nothing came: a port that returns at once must not spin.
    std::this_thread::sleep_until(started + kReadInterval);
  }
  stopped_ = true;
  buffer_.Close();  // a waiting Poll returns at once
}

Status BlockReader::Poll(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) {
  if (stopped_ && !thread_.joinable())
    return MakeError(Error::Code::kNotConnected, "block " + Describe() + " is not open");
  const size_t got = buffer_.Take(out, timeout);
  if (got > 0 || !stopped_) return OkStatus();
  std::lock_guard lock(mutex_);
  if (error_) return *error_;
  return MakeError(Error::Code::kNotConnected, "block " + description_ + ": its reader stopped");
}

void BlockReader::Flush() { buffer_.Discard(); }

std::string BlockReader::Describe() const {
  std::lock_guard lock(mutex_);
  if (!thread_.joinable()) return description_;
  return description_ + (realtime_ ? ", read by its own thread (real-time priority)"
                                   : ", read by its own thread (normal priority: real-time not permitted)");
}

StreamStats BlockReader::Stats() const {
  StreamStats s = source_->Stats();
  s.samples_overflowed = buffer_.delivered_overflow();
  return s;
}

}  // namespace standcal::drivers
