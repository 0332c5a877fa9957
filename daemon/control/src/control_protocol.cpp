#include "standcal/control/control_protocol.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <unordered_set>

namespace standcal::control {

namespace {

using Json = nlohmann::json;                 // for the SAX reader's value types
using OrderedJson = nlohmann::ordered_json;  // replies keep the members' order

// For messages that go back to the client and into the log: printable ASCII
// only (no raw bytes of the request), at most `max` characters.
std::string Printable(std::string_view s, std::size_t max) {
  std::string out;
  for (char c : s.substr(0, max)) out += (c >= 0x20 && c < 0x7F) ? c : '?';
  return out;
}

Error Malformed(const std::string& what) { return MakeError(Error::Code::kProtocol, "malformed request: " + what); }

// nlohmann-json's message without its "[json.exception.parse_error.101] parse
// error at line 1, column 7: " prefix and without the echo of the bytes it
// last read (they may be anything the client sent, and up to the whole line).
std::string DescribeParseError(const nlohmann::detail::exception& ex, const std::string& last_token) {
  if (ex.id == 406) return "number out of range";  // "number overflow parsing '<the digits>'"
  std::string what = ex.what();
  if (what.rfind("[json.exception.", 0) == 0)
    if (const std::size_t at = what.find(": "); at != std::string::npos) what.erase(0, at + 2);
  const std::string echo = "; last read: '" + last_token + "'";
  if (const std::size_t at = what.find(echo); at != std::string::npos) what.erase(at, echo.size());
  return Printable(what, 200);
}

// SAX events of one flat object into FlatJsonObject. Every callback that
// returns false stops the parse with `error` set; nlohmann's own syntax
// errors arrive through parse_error. Depth is 1 inside the object: a second
// '{' or any '[' is refused at once, so no nesting is ever built up.
// (The SAX interface: https://json.nlohmann.me/features/parsing/sax_interface/)
class FlatObjectReader final : public Json::json_sax_t {
 public:
  FlatJsonObject object;
  Error error;

  bool null() override { return Value(JsonValue{}); }
  bool boolean(bool v) override {
    JsonValue j;
    j.type = JsonValue::Type::kBool;
    j.boolean = v;
    return Value(std::move(j));
  }
  bool number_integer(number_integer_t v) override { return Number(static_cast<double>(v)); }
  bool number_unsigned(number_unsigned_t v) override { return Number(static_cast<double>(v)); }
  bool number_float(number_float_t v, const string_t& /*text*/) override { return Number(v); }
  bool string(string_t& v) override {
    if (v.find('\0') != std::string::npos) return Fail(Malformed("NUL character in string"));
    JsonValue j;
    j.type = JsonValue::Type::kString;
    j.string = std::move(v);
    return Value(std::move(j));
  }
  bool binary(binary_t& /*v*/) override { return Fail(Malformed("binary value")); }  // not produced by JSON text
  bool start_object(std::size_t /*elements*/) override {
    if (depth_ > 0) return Nested();
    ++depth_;
    return true;
  }
  bool key(string_t& k) override {
    if (k.find('\0') != std::string::npos) return Fail(Malformed("NUL character in key"));
    if (!keys_.insert(k).second) return Fail(Malformed("duplicate key \"" + Printable(k, 40) + "\""));
    key_ = std::move(k);
    return true;
  }
  bool end_object() override {
    --depth_;
    return true;
  }
  bool start_array(std::size_t /*elements*/) override {
    return depth_ > 0 ? Nested() : Fail(Malformed("expected one JSON object {...}, not an array"));
  }
  bool end_array() override { return true; }  // never reached: every '[' is refused
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    // `position` counts the bytes read, the offending one included.
    const std::size_t at = position > 0 ? position - 1 : 0;
    return Fail(MakeError(Error::Code::kProtocol, "malformed request at byte " + std::to_string(at) + ": " +
                                                      DescribeParseError(ex, last_token)));
  }

 private:
  bool Fail(Error e) {
    error = std::move(e);
    return false;
  }
  bool Nested() {
    return Fail(Malformed("nested objects and arrays are not accepted (at key \"" + Printable(key_, 40) + "\")"));
  }
  bool Number(double v) {
    JsonValue j;
    j.type = JsonValue::Type::kNumber;
    j.number = v;
    return Value(std::move(j));
  }
  bool Value(JsonValue v) {
    if (depth_ != 1) return Fail(Malformed("expected one JSON object {...}"));
    object.members.emplace_back(std::move(key_), std::move(v));
    key_.clear();
    return true;
  }
  int depth_ = 0;
  std::string key_;  // the key whose value comes next
  std::unordered_set<std::string> keys_;
};

// See FlatJsonWriter: whole doubles below 2^53 (exact in an int64) as
// integers, -0 kept as a double so its sign survives, NaN/inf as null.
OrderedJson JsonNumber(double v) {
  if (!std::isfinite(v)) return nullptr;
  constexpr double kExactIntegers = 9007199254740992.0;  // 2^53
  if (v == std::trunc(v) && std::abs(v) < kExactIntegers && !(v == 0 && std::signbit(v)))
    return static_cast<int64_t>(v);
  return v;
}

}  // namespace

const JsonValue* FlatJsonObject::Find(std::string_view key) const {
  for (const auto& m : members)
    if (m.first == key) return &m.second;
  return nullptr;
}

Result<FlatJsonObject> ParseFlatJsonObject(std::string_view text, std::size_t max_bytes) {
  if (text.size() > max_bytes)
    return MakeError(Error::Code::kProtocol, "request longer than " + std::to_string(max_bytes) + " bytes");
  // RFC 8259 §8.1 lets a parser ignore a byte-order mark; nlohmann-json does,
  // a request must not carry one.
  if (text.substr(0, 3) == "\xEF\xBB\xBF") return Malformed("byte-order mark before the object");
  FlatObjectReader reader;
  if (!Json::sax_parse(text.begin(), text.end(), &reader, Json::input_format_t::json, /*strict=*/true,
                       /*ignore_comments=*/false))
    return reader.error.message.empty() ? Malformed("refused") : reader.error;
  return std::move(reader.object);
}

FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, std::string_view value) {
  members_.emplace_back(key, std::string(value));
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, double value) {
  members_.emplace_back(key, value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, int64_t value) {
  members_.emplace_back(key, value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, uint64_t value) {
  members_.emplace_back(key, value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, bool value) {
  members_.emplace_back(key, value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::AddNull(std::string_view key) {
  members_.emplace_back(key, nullptr);
  return *this;
}

std::string FlatJsonWriter::str() const {
  OrderedJson out = OrderedJson::object();
  for (const auto& [key, value] : members_)
    std::visit(
        [&, &key = key](const auto& v) {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>)
            out[key] = JsonNumber(v);
          else
            out[key] = v;
        },
        value);
  // Compact (one line, no spaces); invalid UTF-8 becomes U+FFFD instead of
  // throwing, so every reply can be sent.
  return out.dump(-1, ' ', /*ensure_ascii=*/false, OrderedJson::error_handler_t::replace);
}

const char* ToString(ControlCommandKind kind) {
  switch (kind) {
    case ControlCommandKind::kStatus:
      return "status";
    case ControlCommandKind::kPause:
      return "pause";
    case ControlCommandKind::kResume:
      return "resume";
    case ControlCommandKind::kAbort:
      return "abort";
    case ControlCommandKind::kReport:
      return "report";
    case ControlCommandKind::kSubmit:
      return "submit";
    case ControlCommandKind::kQueue:
      return "queue";
    case ControlCommandKind::kCancel:
      return "cancel";
    case ControlCommandKind::kQueuePause:
      return "queue_pause";
    case ControlCommandKind::kQueueResume:
      return "queue_resume";
  }
  return "?";
}

namespace {

constexpr ControlCommandKind kAllCommands[] = {ControlCommandKind::kStatus,     ControlCommandKind::kPause,
                                               ControlCommandKind::kResume,     ControlCommandKind::kAbort,
                                               ControlCommandKind::kReport,     ControlCommandKind::kSubmit,
                                               ControlCommandKind::kQueue,      ControlCommandKind::kCancel,
                                               ControlCommandKind::kQueuePause, ControlCommandKind::kQueueResume};
constexpr const char* kCommandList = "status|pause|resume|abort|report|submit|queue|cancel|queue_pause|queue_resume";

Error RequestError(const std::string& what) { return MakeError(Error::Code::kProtocol, what); }

// An integer-valued JSON number in [lo, hi].
bool IntegerIn(const JsonValue& v, double lo, double hi) {
  return v.type == JsonValue::Type::kNumber && v.number >= lo && v.number <= hi && v.number == std::floor(v.number);
}

}  // namespace

Result<ControlRequest> ParseControlRequest(std::string_view line, std::size_t max_bytes) {
  Result<FlatJsonObject> obj = ParseFlatJsonObject(line, max_bytes);
  if (!obj) return obj.error();
  ControlRequest req;
  bool have_cmd = false, have_reason = false, have_config = false, have_repeat = false, have_id = false;
  for (const auto& [key, value] : obj->members) {
    if (key == "cmd") {
      if (value.type != JsonValue::Type::kString) return RequestError("\"cmd\" must be a string");
      bool known = false;
      for (ControlCommandKind k : kAllCommands)
        if (value.string == ToString(k)) {
          req.kind = k;
          known = true;
        }
      if (!known) {
        std::string shown;
        for (char c : value.string.substr(0, 32)) shown += (c >= 0x20 && c < 0x7F) ? c : '?';
        return RequestError("unknown cmd '" + shown + "'; expected " + kCommandList);
      }
      have_cmd = true;
    } else if (key == "reason") {
      if (value.type != JsonValue::Type::kString) return RequestError("\"reason\" must be a string");
      if (value.string.size() > kMaxReasonBytes)
        return RequestError("\"reason\" longer than " + std::to_string(kMaxReasonBytes) + " bytes");
      req.reason = value.string;
      have_reason = !value.string.empty();
    } else if (key == "config") {
      if (value.type != JsonValue::Type::kString || value.string.empty() || value.string[0] != '/')
        return RequestError("\"config\" must be an absolute path (a string starting with '/')");
      if (value.string.size() > kMaxConfigPathBytes)
        return RequestError("\"config\" longer than " + std::to_string(kMaxConfigPathBytes) + " bytes");
      req.config_path = value.string;
      have_config = true;
    } else if (key == "repeat") {
      if (!IntegerIn(value, 1, kMaxSubmitRepeat))
        return RequestError("\"repeat\" must be an integer in [1, " + std::to_string(kMaxSubmitRepeat) + "]");
      req.repeat = static_cast<int>(value.number);
      have_repeat = true;
    } else if (key == "id") {
      if (!IntegerIn(value, 1, 9007199254740992.0)) return RequestError("\"id\" must be an integer >= 1");
      req.item_id = static_cast<int64_t>(value.number);
      have_id = true;
    } else {
      return RequestError("unknown key; expected \"cmd\" and, by command, \"reason\", \"config\", \"repeat\", \"id\"");
    }
  }
  if (!have_cmd) return RequestError("missing \"cmd\"");
  const ControlCommandKind k = req.kind;
  if (have_reason && k != ControlCommandKind::kPause && k != ControlCommandKind::kAbort &&
      k != ControlCommandKind::kQueuePause)
    return RequestError("\"reason\" is only accepted with pause, abort and queue_pause");
  if ((have_config || have_repeat) && k != ControlCommandKind::kSubmit)
    return RequestError("\"config\" and \"repeat\" are only accepted with submit");
  if (k == ControlCommandKind::kSubmit && !have_config) return RequestError("submit needs \"config\"");
  if (have_id && k != ControlCommandKind::kCancel) return RequestError("\"id\" is only accepted with cancel");
  if (k == ControlCommandKind::kCancel && !have_id) return RequestError("cancel needs \"id\"");
  return req;
}

const char* ToString(RunPhase phase) {
  switch (phase) {
    case RunPhase::kStarting:
      return "starting";
    case RunPhase::kIdle:
      return "idle";
    case RunPhase::kConnecting:
      return "connecting";
    case RunPhase::kMoving:
      return "moving";
    case RunPhase::kSettling:
      return "settling";
    case RunPhase::kMeasuring:
      return "measuring";
    case RunPhase::kPaused:
      return "paused";
    case RunPhase::kComputing:
      return "computing";
    case RunPhase::kCompleted:
      return "completed";
    case RunPhase::kFailed:
      return "failed";
    case RunPhase::kAborted:
      return "aborted";
    case RunPhase::kStopping:
      return "stopping";
  }
  return "?";
}

std::string FormatErrorReply(std::string_view message) {
  return FlatJsonWriter().Add("ok", false).Add("error", message).str();
}

std::string FormatStatusReply(const StatusSnapshot& s) {
  FlatJsonWriter w;
  w.Add("ok", true).Add("cmd", "status").Add("run_id", s.run_id).Add("phase", ToString(s.phase));
  w.Add("position", s.position).Add("positions_total", s.positions_total);
  w.Add("positions_done", s.positions_done).Add("attempt", s.attempt);
  w.Add("planned_alpha_deg", s.planned_alpha_deg).Add("planned_beta_deg", s.planned_beta_deg);
  w.Add("eta_s", s.eta_s).Add("last_error", s.last_error).Add("last_report_dir", s.last_report_dir);
  w.Add("alpha_spread_deg", s.alpha_spread_deg).Add("beta_spread_deg", s.beta_spread_deg);
  w.Add("alpha_trend_deg_s", s.alpha_trend_deg_s).Add("beta_trend_deg_s", s.beta_trend_deg_s);
  for (int p = 0; p < 3; ++p) {
    const std::string n = std::to_string(p + 1);
    w.Add("a" + n + "_spread", s.accel_spread[p]).Add("a" + n + "_trend_per_s", s.accel_trend_per_s[p]);
  }
  w.Add("dwell_samples", s.dwell_samples);
  w.Add("consistency_ratio", s.consistency_ratio);
  w.Add("turntable_reads_ok", s.turntable.reads_ok).Add("turntable_writes_ok", s.turntable.writes_ok);
  w.Add("turntable_errors", s.turntable.errors).Add("turntable_reconnects", s.turntable.reconnects);
  w.Add("turntable_last_latency_ms", s.turntable.last_latency_ms);
  w.Add("turntable_max_latency_ms", s.turntable.max_latency_ms);
  w.Add("turntable_last_error", s.turntable.last_error);
  w.Add("block_frames_ok", s.block.frames_ok).Add("block_frames_bad_crc", s.block.frames_bad_crc);
  w.Add("block_garbage_bytes", s.block.garbage_bytes);
  w.Add("block_samples_missing", s.block.samples_missing);
  w.Add("block_reconnects", s.block.reconnects).Add("block_io_errors", s.block.io_errors);
  w.Add("block_last_error", s.block.last_error);
  w.Add("updated_utc", s.updated_utc);
  return w.str();
}

std::string FormatQueuedReply(ControlCommandKind kind, const StatusSnapshot& s) {
  FlatJsonWriter w;
  w.Add("ok", true)
      .Add("cmd", ToString(kind))
      .Add("queued", true)
      .Add("run_id", s.run_id)
      .Add("phase", ToString(s.phase));
  if (kind == ControlCommandKind::kReport) w.Add("last_report_dir", s.last_report_dir);
  return w.str();
}

}  // namespace standcal::control
