#pragma once
// One request and its reply lines (or none), over any ByteTransport (TCP, a
// serial line): the transport layer of command-set controllers
// (docs/protocols.md §5). Not thread-safe: the caller serialises requests.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "standcal/drivers/serial_transport.hpp"

namespace standcal::drivers {

class CommandLink {
 public:
  CommandLink(std::unique_ptr<ByteTransport> transport, std::string send_terminator, std::string reply_terminator,
              size_t max_reply_bytes);

  Status Open() { return transport_->Open(); }
  void Close();
  bool IsOpen() const { return transport_->IsOpen(); }

  // Discards whatever arrived unasked (a late reply to an earlier request:
  // counted in stale_bytes), sends `request` + the send terminator and
  // returns the next reply line without its terminator. kTimeout when no
  // complete line arrives within `timeout` (the message shows any partial
  // bytes), kProtocol when the line exceeds max_reply_bytes, kIo when the
  // link fails.
  Result<std::string> Transact(const std::string& request, std::chrono::milliseconds timeout);
  // The two halves of an exchange: a command (without `terminate` it goes
  // out without the send terminator: a single-character command), after
  // discarding what arrived unasked; then each reply line, read by
  // `deadline`. `interrupted` (may be empty) is polled at least every 50 ms
  // while waiting: true ends the wait with kCancelled. `request` is only
  // for messages.
  Status Send(const std::string& request, bool terminate, std::chrono::milliseconds timeout);
  Result<std::string> ReadLine(const std::string& request, std::chrono::steady_clock::time_point deadline,
                               std::chrono::milliseconds timeout, const std::function<bool()>& interrupted);
  // Reads and discards until the line has been quiet for `quiet`, at most `limit`.
  void Drain(std::chrono::milliseconds quiet, std::chrono::milliseconds limit);

  uint64_t stale_bytes() const { return stale_bytes_; }
  std::string Describe() const { return transport_->Describe(); }

 private:
  Status DiscardUnasked();
  std::unique_ptr<ByteTransport> transport_;
  std::string send_term_, reply_term_;
  size_t max_reply_;
  std::string pending_;  // bytes after the last reply's terminator
  uint64_t stale_bytes_ = 0;
};

}  // namespace standcal::drivers
