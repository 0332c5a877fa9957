#include "standcal/control/control_protocol.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace standcal::control {

namespace {

Error ParseError(std::size_t pos, const std::string& what) {
  return MakeError(Error::Code::kProtocol, "malformed request at byte " + std::to_string(pos) + ": " + what);
}

// A strict recursive-descent reader for one flat object. Each method returns
// false after recording the first error; positions are byte offsets.
class Reader {
 public:
  explicit Reader(std::string_view text) : s_(text) {}

  Result<FlatJsonObject> Object() {
    FlatJsonObject obj;
    SkipWs();
    if (!Eat('{')) return ParseError(i_, "expected '{'");
    SkipWs();
    if (Eat('}')) return Finish(std::move(obj));
    for (;;) {
      SkipWs();
      std::string key;
      if (Peek() != '"') return ParseError(i_, "expected a string key");
      if (!String(key)) return err_;
      for (const auto& m : obj.members)
        if (m.first == key) return ParseError(i_, "duplicate key \"" + Printable(key) + "\"");
      SkipWs();
      if (!Eat(':')) return ParseError(i_, "expected ':'");
      SkipWs();
      JsonValue v;
      if (!Value(v)) return err_;
      obj.members.emplace_back(std::move(key), std::move(v));
      SkipWs();
      if (Eat(',')) continue;
      if (Eat('}')) return Finish(std::move(obj));
      return ParseError(i_, "expected ',' or '}'");
    }
  }

 private:
  Result<FlatJsonObject> Finish(FlatJsonObject obj) {
    SkipWs();
    if (i_ != s_.size()) return ParseError(i_, "unexpected bytes after the object");
    return obj;
  }
  int Peek() const { return i_ < s_.size() ? static_cast<unsigned char>(s_[i_]) : -1; }
  bool Eat(char c) {
    if (Peek() == static_cast<unsigned char>(c)) {
      ++i_;
      return true;
    }
    return false;
  }
  void SkipWs() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\r' || s_[i_] == '\n')) ++i_;
  }
  bool Fail(std::size_t pos, const std::string& what) {
    err_ = ParseError(pos, what);
    return false;
  }
  bool Literal(std::string_view word) {
    if (s_.substr(i_, word.size()) != word) return Fail(i_, "invalid value");
    i_ += word.size();
    return true;
  }

  bool Value(JsonValue& v) {
    const int c = Peek();
    if (c == '"') {
      v.type = JsonValue::Type::kString;
      return String(v.string);
    }
    if (c == '{' || c == '[') return Fail(i_, "nested objects and arrays are not accepted");
    if (c == 't') {
      v.type = JsonValue::Type::kBool;
      v.boolean = true;
      return Literal("true");
    }
    if (c == 'f') {
      v.type = JsonValue::Type::kBool;
      v.boolean = false;
      return Literal("false");
    }
    if (c == 'n') {
      v.type = JsonValue::Type::kNull;
      return Literal("null");
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
      v.type = JsonValue::Type::kNumber;
      return Number(v.number);
    }
    return Fail(i_, c < 0 ? "unexpected end of input" : "invalid value");
  }

  bool Digits() {
    const std::size_t start = i_;
    while (Peek() >= '0' && Peek() <= '9') ++i_;
    return i_ > start;
  }

  // JSON number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
  bool Number(double& out) {
    const std::size_t start = i_;
    Eat('-');
    if (Eat('0')) {
      if (Peek() >= '0' && Peek() <= '9') return Fail(i_, "leading zeros are not allowed");
    } else if (!Digits()) {
      return Fail(i_, "expected a digit");
    }
    if (Eat('.') && !Digits()) return Fail(i_, "expected a digit after '.'");
    if (Peek() == 'e' || Peek() == 'E') {
      ++i_;
      if (!Eat('+')) Eat('-');
      if (!Digits()) return Fail(i_, "expected exponent digits");
    }
    // strtod needs a terminated copy; the text is short and already validated.
    const std::string text(s_.substr(start, i_ - start));
    errno = 0;
    char* end = nullptr;
    out = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || (errno == ERANGE && std::isinf(out)))
      return Fail(start, "number out of range");
    return true;
  }

  bool Hex4(uint32_t& cp) {
    if (i_ + 4 > s_.size()) return Fail(i_, "truncated \\u escape");
    cp = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = s_[i_++];
      cp <<= 4;
      if (h >= '0' && h <= '9')
        cp |= static_cast<uint32_t>(h - '0');
      else if (h >= 'a' && h <= 'f')
        cp |= static_cast<uint32_t>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        cp |= static_cast<uint32_t>(h - 'A' + 10);
      else
        return Fail(i_ - 1, "invalid hex digit in \\u escape");
    }
    return true;
  }

  static void AppendUtf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  // Validates one UTF-8 sequence starting at i_ (RFC 3629: no overlongs, no
  // surrogates, at most U+10FFFF) and copies it.
  bool Utf8(std::string& out) {
    const std::size_t start = i_;
    const auto b0 = static_cast<unsigned char>(s_[i_]);
    int len;
    uint32_t cp, min;
    if (b0 >= 0xC2 && b0 <= 0xDF) {
      len = 2;
      cp = b0 & 0x1F;
      min = 0x80;
    } else if (b0 >= 0xE0 && b0 <= 0xEF) {
      len = 3;
      cp = b0 & 0x0F;
      min = 0x800;
    } else if (b0 >= 0xF0 && b0 <= 0xF4) {
      len = 4;
      cp = b0 & 0x07;
      min = 0x10000;
    } else
      return Fail(start, "invalid UTF-8");
    if (i_ + len > s_.size()) return Fail(start, "truncated UTF-8 sequence");
    for (int k = 1; k < len; ++k) {
      const auto b = static_cast<unsigned char>(s_[i_ + k]);
      if ((b & 0xC0) != 0x80) return Fail(start, "invalid UTF-8");
      cp = (cp << 6) | (b & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return Fail(start, "invalid UTF-8");
    out.append(s_.substr(i_, len));
    i_ += len;
    return true;
  }

  bool String(std::string& out) {
    const std::size_t start = i_;
    if (!Eat('"')) return Fail(i_, "expected '\"'");
    for (;;) {
      if (i_ >= s_.size()) return Fail(start, "unterminated string");
      const auto c = static_cast<unsigned char>(s_[i_]);
      if (c == '"') {
        ++i_;
        return true;
      }
      if (c < 0x20) return Fail(i_, "control character in string");
      if (c >= 0x80) {
        if (!Utf8(out)) return false;
        continue;
      }
      if (c != '\\') {
        out += static_cast<char>(c);
        ++i_;
        continue;
      }
      ++i_;
      if (i_ >= s_.size()) return Fail(i_, "unterminated escape");
      const char e = s_[i_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          uint32_t cp;
          if (!Hex4(cp)) return false;
          if (cp >= 0xDC00 && cp <= 0xDFFF) return Fail(i_ - 6, "unpaired low surrogate");
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            uint32_t lo;
            if (!(Eat('\\') && Eat('u'))) return Fail(i_, "unpaired high surrogate");
            if (!Hex4(lo)) return false;
            if (lo < 0xDC00 || lo > 0xDFFF) return Fail(i_ - 6, "unpaired high surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          if (cp == 0) return Fail(i_ - 6, "NUL character in string");
          AppendUtf8(out, cp);
          break;
        }
        default:
          return Fail(i_ - 1, "invalid escape");
      }
    }
  }

  // For messages: the key with anything odd replaced, at most 40 bytes.
  static std::string Printable(const std::string& s) {
    std::string out;
    for (char c : s.substr(0, 40)) out += (c >= 0x20 && c < 0x7F && c != '"' && c != '\\') ? c : '?';
    return out;
  }

  std::string_view s_;
  std::size_t i_ = 0;
  Error err_;
};

std::string FormatDouble(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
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
  return Reader(text).Object();
}

void AppendJsonString(std::string& out, std::string_view s) {
  out += '"';
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20 || c == 0x7F) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;  // UTF-8 passes through; our own strings are UTF-8
        }
    }
  }
  out += '"';
}

void FlatJsonWriter::Key(std::string_view key) {
  if (!first_) out_ += ',';
  first_ = false;
  AppendJsonString(out_, key);
  out_ += ':';
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, std::string_view value) {
  Key(key);
  AppendJsonString(out_, value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, double value) {
  Key(key);
  out_ += std::isfinite(value) ? FormatDouble(value) : "null";
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, int64_t value) {
  Key(key);
  out_ += std::to_string(value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, uint64_t value) {
  Key(key);
  out_ += std::to_string(value);
  return *this;
}
FlatJsonWriter& FlatJsonWriter::Add(std::string_view key, bool value) {
  Key(key);
  out_ += value ? "true" : "false";
  return *this;
}
FlatJsonWriter& FlatJsonWriter::AddNull(std::string_view key) {
  Key(key);
  out_ += "null";
  return *this;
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
