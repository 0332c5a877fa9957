// libFuzzer target: the control-socket request parser and reply writer
// (standcal/control/control_protocol.hpp; nlohmann-json underneath).
//
// Random lines through ParseFlatJsonObject and ParseControlRequest. Checked:
//  - an accepted object has unique keys, and writing it back with
//    FlatJsonWriter and parsing that again gives the same members (strings
//    byte for byte, numbers exactly);
//  - an accepted request has a known command, a reason only with
//    pause/abort/queue_pause and at most kMaxReasonBytes of it, a config path
//    (absolute) and repeat (1..100) only with submit, an id (>= 1) only with
//    cancel;
//  - every error message is short printable ASCII (it is sent back to the
//    client and logged: no raw bytes from the request may leak into it);
//  - the byte limit is enforced;
//  - FormatErrorReply(any message) is one line and a parseable object unless
//    the message holds a NUL (written as \u0000, which the reader refuses);
//    it quotes the message exactly unless that is not valid UTF-8 (then the
//    bad bytes are U+FFFD).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "standcal/control/control_protocol.hpp"

using namespace standcal::control;

namespace {

#define CHECK(cond)                \
  do {                             \
    if (!(cond)) __builtin_trap(); \
  } while (0)

bool SafeMessage(const std::string& m) {
  if (m.empty() || m.size() > 400) return false;
  for (char ch : m) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c > 0x7E) return false;
  }
  return true;
}

bool SameValue(const JsonValue& a, const JsonValue& b) {
  if (a.type != b.type) return false;
  switch (a.type) {
    case JsonValue::Type::kString:
      return a.string == b.string;
    case JsonValue::Type::kNumber:
      return a.number == b.number && std::signbit(a.number) == std::signbit(b.number);
    case JsonValue::Type::kBool:
      return a.boolean == b.boolean;
    case JsonValue::Type::kNull:
      return true;
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  // --- the flat object reader
  const auto obj = ParseFlatJsonObject(text);
  if (size > 4096) CHECK(!obj.ok());
  if (obj.ok()) {
    FlatJsonWriter w;
    for (size_t i = 0; i < obj->members.size(); ++i) {
      const auto& [key, value] = obj->members[i];
      for (size_t j = i + 1; j < obj->members.size(); ++j) CHECK(obj->members[j].first != key);
      CHECK(obj->Find(key) == &value);
      CHECK(std::isfinite(value.number));
      switch (value.type) {
        case JsonValue::Type::kString:
          w.Add(key, value.string);
          break;
        case JsonValue::Type::kNumber:
          w.Add(key, value.number);
          break;
        case JsonValue::Type::kBool:
          w.Add(key, value.boolean);
          break;
        case JsonValue::Type::kNull:
          w.AddNull(key);
          break;
      }
    }
    const std::string again = w.str();
    CHECK(again.find('\n') == std::string::npos);
    const auto reparsed = ParseFlatJsonObject(again, again.size());
    CHECK(reparsed.ok());
    CHECK(reparsed->members.size() == obj->members.size());
    for (size_t i = 0; i < obj->members.size(); ++i) {
      CHECK(reparsed->members[i].first == obj->members[i].first);
      CHECK(SameValue(reparsed->members[i].second, obj->members[i].second));
    }
  } else {
    CHECK(SafeMessage(obj.error().message));
  }

  // A tighter limit than the input: always refused, whatever the bytes.
  if (size > 0) CHECK(!ParseFlatJsonObject(text, size - 1).ok());

  // --- the request parser
  const auto req = ParseControlRequest(text);
  if (req.ok()) {
    CHECK(obj.ok());
    CHECK(obj->Find("cmd") != nullptr);
    CHECK(std::string_view(ToString(req->kind)) == obj->Find("cmd")->string);
    CHECK(req->reason.size() <= kMaxReasonBytes);
    if (!req->reason.empty())
      CHECK(req->kind == ControlCommandKind::kPause || req->kind == ControlCommandKind::kAbort ||
            req->kind == ControlCommandKind::kQueuePause);
    for (const auto& m : obj->members)
      CHECK(m.first == "cmd" || m.first == "reason" || m.first == "config" || m.first == "repeat" || m.first == "id");
    // submit: an absolute path and 1..100 repeats; the other commands take neither.
    if (req->kind == ControlCommandKind::kSubmit) {
      CHECK(!req->config_path.empty() && req->config_path[0] == '/' && req->config_path.size() <= kMaxConfigPathBytes);
      CHECK(req->repeat >= 1 && req->repeat <= kMaxSubmitRepeat);
    } else {
      CHECK(req->config_path.empty() && obj->Find("config") == nullptr && obj->Find("repeat") == nullptr);
    }
    // cancel: an item id >= 1; the other commands take none.
    if (req->kind == ControlCommandKind::kCancel)
      CHECK(req->item_id >= 1);
    else
      CHECK(obj->Find("id") == nullptr);
  } else {
    CHECK(SafeMessage(req.error().message));
  }

  // --- replies quoting arbitrary text stay one line of valid JSON.
  const std::string reply = FormatErrorReply(text);
  CHECK(reply.find('\n') == std::string::npos);
  const auto parsed_reply = ParseFlatJsonObject(reply, reply.size());
  bool has_nul = false, has_high = false;
  for (char c : text) {
    has_nul = has_nul || c == '\0';
    has_high = has_high || static_cast<unsigned char>(c) >= 0x80;
  }
  CHECK(parsed_reply.ok() == !has_nul);
  if (parsed_reply.ok()) {
    const JsonValue* e = parsed_reply->Find("error");
    CHECK(e != nullptr && e->type == JsonValue::Type::kString);
    CHECK(e->string == text || (has_high && e->string.find("\xEF\xBF\xBD") != std::string::npos));
    const JsonValue* ok = parsed_reply->Find("ok");
    CHECK(ok != nullptr && ok->type == JsonValue::Type::kBool && !ok->boolean);
  }
  return 0;
}
