#pragma once
// SampleBuffer: the bounded queue between a block's reader thread and the
// thread that consumes its samples (BlockReader, docs/protocols.md §3). The
// reader never waits for the consumer: when the buffer is full the oldest
// sample is dropped and the gap it leaves is carried by the next one
// (LossesBefore::overflowed), so a consumer that falls behind sees exactly
// which samples it lost and why, and nothing is lost silently.
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include "standcal/drivers/accelerometer_block.hpp"

namespace standcal::drivers {

class SampleBuffer {
 public:
  explicit SampleBuffer(size_t capacity);

  // The reader: appends the samples (moved from `samples`, which is left
  // empty). A sample that arrived (BlockSample::time) before the last
  // Discard() was in flight during it and is dropped as discarded.
  void Push(std::vector<BlockSample>& samples);
  // The consumer: waits at most `timeout` for a sample (less once Close()d),
  // then moves every buffered sample to `out`. Returns how many.
  size_t Take(std::vector<BlockSample>& out, std::chrono::milliseconds timeout);
  // Drops what is buffered and whatever arrived before now: a deliberate
  // discard, not a loss (the next sample carries no overflow).
  void Discard();
  // A closed buffer does not make Take wait (its reader has stopped); Open()
  // undoes it.
  void Close();
  void Open();

  size_t capacity() const { return capacity_; }
  size_t size() const;
  size_t high_water() const;  // the most samples ever buffered at once
  // Samples dropped for space that reached the consumer as gaps (the sum of
  // LossesBefore::overflowed over the samples Take delivered).
  uint64_t delivered_overflow() const;

 private:
  const size_t capacity_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<BlockSample> ring_;
  size_t head_ = 0, count_ = 0, high_water_ = 0;
  std::chrono::steady_clock::time_point discard_before_{};
  uint64_t delivered_overflow_ = 0;
  bool closed_ = false;
};

}  // namespace standcal::drivers
