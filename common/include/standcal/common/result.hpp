#pragma once
// Errors as values, for every layer (drivers, simulator, daemon). Header-only,
// so any library can include it without linking the drivers.
//
// The error conventions of standcal, one per layer (this is the one place
// they are written down):
//
//  * Configuration loaders (`Options::FromYaml`, `LoadDaemonConfig`, the
//    plan loader) run at start-up and throw config::ConfigError naming the
//    file, the key path and what is allowed. Nothing else throws on purpose.
//  * An options struct's `Validate()` is a pure predicate for those loaders
//    and for fuzzing: "" when valid, else the problem in words.
//  * Every operation that can fail at run time — a device request, a store
//    transaction, a socket, a step of the run loop — returns `Status` or
//    `Result<T>`. Both are [[nodiscard]]: ignoring one is a compile warning
//    (an error in this project's build), so every failure is either handled
//    or passed on, with a message for people (what, where, the numbers).
//  * The estimator is pure computation and reports failures in its result
//    structs (`summary.ok`, `summary.message`), never by throwing.
//  * The run loop never throws and never lets an exception out: it ends
//    every run in a safe state described by its RunSummary.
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

inline const char* ToString(Error::Code code) {
  switch (code) {
    case Error::Code::kTimeout:
      return "timeout";
    case Error::Code::kIo:
      return "i/o error";
    case Error::Code::kProtocol:
      return "protocol error";
    case Error::Code::kDeviceFault:
      return "device fault";
    case Error::Code::kMissedTarget:
      return "missed target";
    case Error::Code::kInvalidArgument:
      return "invalid argument";
    case Error::Code::kNotConnected:
      return "not connected";
    case Error::Code::kCancelled:
      return "cancelled";
    case Error::Code::kInternal:
      return "internal error";
  }
  return "unknown error";
}

// Minimal expected<T, Error> (C++23's std::expected is not in GCC 12's C++20
// mode). [[nodiscard]] on the class makes every function returning one
// [[nodiscard]].
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(implicit)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(implicit)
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
