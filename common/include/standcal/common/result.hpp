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
//  * An options struct's `Validate()` is a pure check for those loaders and
//    for fuzzing: a [[nodiscard]] `Status`, ok when valid, else
//    kInvalidArgument with the problem in words (`InvalidArgument` below).
//    The loaders turn it into a ConfigError naming the file and key.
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
    // The device answered the request with an error of its own (a NAK, an
    // `ER nn TEXT`, a SCPI error-queue entry, a Modbus exception such as
    // "illegal data value"): it was not carried out. The message holds the
    // device's text. Retrying the same request cannot help.
    kRefused,
    // The device said "not now" (busy, try again) and still did after the
    // driver's bounded back-off: a passing refusal.
    kBusy,
    // The device reported an error after which nothing more may be done
    // (a description's `fatal` class): the run stops.
    kFatal,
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
    case Error::Code::kRefused:
      return "refused";
    case Error::Code::kBusy:
      return "busy";
    case Error::Code::kFatal:
      return "fatal device error";
  }
  return "unknown error";
}

// The classes of device faults (docs/protocols.md §5, "Faults told apart"):
// what a failed request means for the one who made it.
//  - link: the connection failed (no reply in time, a disconnect, a bad
//    CRC): re-made with back-off; only this leaves a run to be continued.
//  - transient (kBusy): the device asked to be asked again later.
//  - protocol (kProtocol): a reply the protocol or the description does not
//    allow; asking again (or reconnecting) cannot make it match.
//  - refusal (kRefused) and fatal (kFatal): the device's own error text.
inline bool IsLinkError(Error::Code code) {
  return code == Error::Code::kTimeout || code == Error::Code::kIo || code == Error::Code::kNotConnected;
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
// What an options struct's Validate() returns for options that are not valid.
inline Error InvalidArgument(std::string message) {
  return MakeError(Error::Code::kInvalidArgument, std::move(message));
}

}  // namespace standcal
