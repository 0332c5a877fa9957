#pragma once
// poll()-based read/write on a non-blocking descriptor, shared by the transports
// (termios, libserialport, TCP).
#include <chrono>
#include <cstdint>
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::drivers::detail {
Result<size_t> PollRead(int fd, uint8_t* buf, size_t size, std::chrono::milliseconds timeout, const std::string& name);
// socket: send(MSG_NOSIGNAL) instead of write(), so a peer that closed the
// connection is an error value rather than SIGPIPE.
Status PollWrite(int fd, const uint8_t* buf, size_t size, std::chrono::milliseconds timeout, const std::string& name,
                 bool socket = false);
}  // namespace standcal::drivers::detail
