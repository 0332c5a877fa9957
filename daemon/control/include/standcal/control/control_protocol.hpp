#pragma once
// The control socket's wire format: one line of JSON per request, one per reply.
// Only flat objects are used — string keys mapping to strings, numbers,
// booleans or null — so the request reader accepts exactly that and nothing
// else. The JSON itself is read and written by nlohmann-json (its SAX reader,
// which never throws here, and its serializer); this header keeps the flat
// view the rest of the service uses, so nlohmann-json stays private to this
// part. Everything here is pure (no I/O, no globals) so the request parser
// can be fuzzed on its own (fuzz/fuzz_control_request.cpp).
//
//   request:  {"cmd":"status"}            {"cmd":"abort","reason":"operator: block loose"}
//   reply:    {"ok":true,"cmd":"status","phase":"measuring","position":3,...}
//             {"ok":false,"error":"unknown cmd 'stats'; expected status|pause|resume|abort|report|..."}
//   the daemon's run queue (docs/daemon.md §3, §7):
//             {"cmd":"submit","config":"/etc/standcal/verify.yaml","repeat":3}
//             {"cmd":"queue"}  {"cmd":"cancel","id":7}  {"cmd":"queue_pause"}  {"cmd":"queue_resume"}
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "standcal/common/result.hpp"
#include "standcal/drivers/accelerometer_block.hpp"
#include "standcal/drivers/turntable.hpp"

namespace standcal::control {

struct JsonValue {
  enum class Type { kString, kNumber, kBool, kNull };
  Type type = Type::kNull;
  std::string string;    // kString: the decoded text (UTF-8)
  double number = 0;     // kNumber
  bool boolean = false;  // kBool
};

// Members in the order they appeared; keys are unique (duplicates are rejected).
struct FlatJsonObject {
  std::vector<std::pair<std::string, JsonValue>> members;
  const JsonValue* Find(std::string_view key) const;
};

// Parses exactly one flat JSON object (RFC 8259 grammar, surrounding JSON
// whitespace allowed) from `text`. Rejected, with a message saying where and
// why that is safe to send back (short printable ASCII): input longer than
// `max_bytes` (checked before any parsing), anything but one object (a
// leading byte-order mark included), nesting (objects/arrays as values: depth
// 1 is the most there is), duplicate keys, trailing bytes, invalid escapes or
// UTF-8, control characters or NUL in strings, numbers that are not JSON
// numbers or overflow a double. Integers are returned as doubles.
Result<FlatJsonObject> ParseFlatJsonObject(std::string_view text, std::size_t max_bytes = 4096);

// Builds one flat JSON object, members in the order added (a repeated key
// keeps its first place and takes the last value). Doubles that hold an
// integer below 2^53 are written without a fraction ("3", not "3.0": clients
// that type JSON numbers by their spelling, like Python's json, keep reading
// whole values as integers); other doubles in the shortest form that reads back exactly; NaN and
// infinities, which JSON lacks, become null. Strings are written as UTF-8;
// bytes that are not valid UTF-8 become U+FFFD, so a reply is always valid JSON.
class FlatJsonWriter {
 public:
  FlatJsonWriter& Add(std::string_view key, std::string_view value);
  FlatJsonWriter& Add(std::string_view key, const char* value) { return Add(key, std::string_view(value)); }
  FlatJsonWriter& Add(std::string_view key, const std::string& value) { return Add(key, std::string_view(value)); }
  FlatJsonWriter& Add(std::string_view key, double value);
  FlatJsonWriter& Add(std::string_view key, int64_t value);
  FlatJsonWriter& Add(std::string_view key, uint64_t value);
  FlatJsonWriter& Add(std::string_view key, int value) { return Add(key, int64_t{value}); }
  FlatJsonWriter& Add(std::string_view key, bool value);
  FlatJsonWriter& AddNull(std::string_view key);
  std::string str() const;  // without a newline

 private:
  using Scalar = std::variant<std::nullptr_t, bool, int64_t, uint64_t, double, std::string>;
  std::vector<std::pair<std::string, Scalar>> members_;
};

// The first five act on the run in progress; the others on the daemon's
// run queue (IsQueueCommand).
enum class ControlCommandKind {
  kStatus,
  kPause,
  kResume,
  kAbort,
  kReport,
  kSubmit,
  kQueue,
  kCancel,
  kQueuePause,
  kQueueResume
};
const char* ToString(ControlCommandKind kind);  // "status", …, "queue_pause"
inline bool IsQueueCommand(ControlCommandKind k) { return k >= ControlCommandKind::kSubmit; }

struct ControlRequest {
  ControlCommandKind kind = ControlCommandKind::kStatus;
  std::string reason;       // optional, for pause/abort/queue_pause; at most kMaxReasonBytes
  std::string config_path;  // submit: absolute, at most kMaxConfigPathBytes
  int repeat = 1;           // submit: 1 ≤ repeat ≤ kMaxSubmitRepeat
  int64_t item_id = 0;      // cancel: ≥ 1
};
inline constexpr std::size_t kMaxReasonBytes = 200;
inline constexpr std::size_t kMaxConfigPathBytes = 1024;
inline constexpr int kMaxSubmitRepeat = 100;

// One request line (without its newline). Keys: "cmd" (required, one of the
// commands), "reason" (optional string, pause/abort/queue_pause only),
// "config" (submit: required, an absolute path), "repeat" (submit: optional
// integer, 1..100), "id" (cancel: required integer ≥ 1). Anything else is an
// error whose message is safe to send back to the client.
Result<ControlRequest> ParseControlRequest(std::string_view line, std::size_t max_bytes = 4096);

// What the daemon is doing, as the control socket and STATUS= report it.
enum class RunPhase {
  kStarting,
  kIdle,
  kConnecting,
  kMoving,
  kSettling,
  kMeasuring,
  kPaused,
  kComputing,
  kCompleted,
  kFailed,
  kAborted,
  kStopping
};
const char* ToString(RunPhase phase);  // "starting", "idle", …

// The run loop's published state. The run loop fills it (StatusBoard::Update);
// the control socket only reads copies.
struct StatusSnapshot {
  std::string run_id;
  RunPhase phase = RunPhase::kStarting;
  int position = 0;  // 1-based number of the position being worked on (0: none)
  int positions_total = 0;
  int positions_done = 0;  // with a passing measurement
  int attempt = 0;         // of the current position
  double planned_alpha_deg = std::numeric_limits<double>::quiet_NaN();
  double planned_beta_deg = std::numeric_limits<double>::quiet_NaN();
  double eta_s = std::numeric_limits<double>::quiet_NaN();  // to the end of the run
  std::string last_error;
  std::string last_report_dir;
  // Live check values of the current dwell (NaN until known).
  double alpha_spread_deg = std::numeric_limits<double>::quiet_NaN();
  double beta_spread_deg = std::numeric_limits<double>::quiet_NaN();
  double alpha_trend_deg_s = std::numeric_limits<double>::quiet_NaN();
  double beta_trend_deg_s = std::numeric_limits<double>::quiet_NaN();
  double accel_spread[3] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::quiet_NaN()};
  double accel_trend_per_s[3] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                                 std::numeric_limits<double>::quiet_NaN()};
  int64_t dwell_samples = 0;
  // σ_min / σ of the last estimation (docs/estimator.md §Consistency; NaN before).
  double consistency_ratio = std::numeric_limits<double>::quiet_NaN();
  drivers::IoStats turntable;
  drivers::StreamStats block;
  std::string updated_utc;  // when the run loop last updated this
};

// Replies. Every reply has "ok"; failed ones have "error".
std::string FormatErrorReply(std::string_view message);
std::string FormatStatusReply(const StatusSnapshot& status);
// For pause/resume/abort/report: the command was queued for the run loop,
// which acts on it at its next check (state changes show in status).
std::string FormatQueuedReply(ControlCommandKind kind, const StatusSnapshot& status);

}  // namespace standcal::control
