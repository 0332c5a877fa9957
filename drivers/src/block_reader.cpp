#include "standcal/drivers/block_reader.hpp"

#include <pthread.h>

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
    if (!batch.empty()) {
      buffer_.Push(batch);
      std::this_thread::sleep_until(started + kReadInterval);
    }
    if (!polled.ok()) {
      std::lock_guard lock(mutex_);
      error_ = polled.error();
      break;
    }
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
  return description_;
}

StreamStats BlockReader::Stats() const {
  StreamStats s = source_->Stats();
  s.samples_overflowed = buffer_.delivered_overflow();
  return s;
}

}  // namespace standcal::drivers
