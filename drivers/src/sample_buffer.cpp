#include "standcal/drivers/sample_buffer.hpp"

#include <algorithm>

namespace standcal::drivers {

SampleBuffer::SampleBuffer(size_t capacity) : capacity_(std::max<size_t>(capacity, 1)) { ring_.resize(capacity_); }

void SampleBuffer::Push(std::vector<BlockSample>& samples) {
  {
    std::lock_guard lock(mu_);
    for (BlockSample& s : samples) {
      if (s.time < discard_before_) continue;
      if (count_ == capacity_) {
        // Drop the oldest; the next one inherits the gap (and what was lost
        // before the dropped one).
        BlockSample& dropped = ring_[head_];
        head_ = (head_ + 1) % capacity_;
        --count_;
        LossesBefore carried = dropped.losses;
        ++carried.overflowed;
        if (count_ > 0)
          ring_[head_].losses.Add(carried);
        else
          s.losses.Add(carried);
      }
      ring_[(head_ + count_) % capacity_] = std::move(s);
      ++count_;
    }
    high_water_ = std::max(high_water_, count_);
  }
  samples.clear();
  cv_.notify_all();
}

size_t SampleBuffer::Take(std::vector<BlockSample>& out, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  if (count_ == 0 && !closed_) cv_.wait_for(lock, timeout, [&] { return count_ > 0 || closed_; });
  const size_t n = count_;
  out.reserve(out.size() + n);
  for (size_t k = 0; k < n; ++k) {
    BlockSample& s = ring_[(head_ + k) % capacity_];
    delivered_overflow_ += s.losses.overflowed;
    out.push_back(std::move(s));
  }
  head_ = (head_ + n) % capacity_;
  count_ = 0;
  return n;
}

void SampleBuffer::Discard() {
  std::lock_guard lock(mu_);
  head_ = count_ = 0;
  discard_before_ = std::chrono::steady_clock::now();
}

void SampleBuffer::Close() {
  {
    std::lock_guard lock(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

void SampleBuffer::Open() {
  std::lock_guard lock(mu_);
  closed_ = false;
}

size_t SampleBuffer::size() const {
  std::lock_guard lock(mu_);
  return count_;
}

size_t SampleBuffer::high_water() const {
  std::lock_guard lock(mu_);
  return high_water_;
}

uint64_t SampleBuffer::delivered_overflow() const {
  std::lock_guard lock(mu_);
  return delivered_overflow_;
}

}  // namespace standcal::drivers
