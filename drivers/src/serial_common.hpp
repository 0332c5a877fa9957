#pragma once
// poll()-based read/write on a non-blocking descriptor, shared by both transports.
#include <chrono>
#include <cstdint>
#include <string>

#include "standcal/drivers/result.hpp"

namespace standcal::drivers::detail {
Result<size_t> PollRead(int fd, uint8_t* buf, size_t size, std::chrono::milliseconds timeout,
                        const std::string& name);
Status PollWrite(int fd, const uint8_t* buf, size_t size, std::chrono::milliseconds timeout,
                 const std::string& name);
}  // namespace standcal::drivers::detail
