#include "standcal/drivers/result.hpp"

namespace standcal {

const char* ToString(Error::Code code) {
  switch (code) {
    case Error::Code::kTimeout: return "timeout";
    case Error::Code::kIo: return "i/o error";
    case Error::Code::kProtocol: return "protocol error";
    case Error::Code::kDeviceFault: return "device fault";
    case Error::Code::kMissedTarget: return "missed target";
    case Error::Code::kInvalidArgument: return "invalid argument";
    case Error::Code::kNotConnected: return "not connected";
    case Error::Code::kCancelled: return "cancelled";
    case Error::Code::kInternal: return "internal error";
  }
  return "unknown error";
}

}  // namespace standcal
