#pragma once
// Errors as values: the control loop never throws (DEVELOPERS.md, Standards).
#include <string>
#include <utility>
#include <variant>

namespace standcal {

struct Error {
  enum class Code {
    kTimeout,       // no answer in time
    kIo,            // transport failure: disconnect, CRC error, short read
    kProtocol,      // exception reply or malformed data
    kDeviceFault,   // the device reports a fault / e-stop / limit
    kMissedTarget,  // move ended outside the deadband after all retries
    kInvalidArgument,
    kNotConnected,
    kCancelled,
    kInternal,
  };
  Code code = Code::kInternal;
  std::string message;  // for people: what, where, the numbers
};

const char* ToString(Error::Code code);

// Minimal expected<T, Error> (C++23's std::expected is not in GCC 12's C++20 mode).
template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}            // NOLINT(implicit)
  Result(Error error) : v_(std::move(error)) {}        // NOLINT(implicit)
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  // By value, not T&&: `for (auto& e : f().value())` must not dangle (the
  // temporary Result dies before the loop runs; ASan caught a test doing it).
  T value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

struct Ok {};
using Status = Result<Ok>;
inline Status OkStatus() { return Ok{}; }
inline Error MakeError(Error::Code code, std::string message) { return Error{code, std::move(message)}; }

}  // namespace standcal
