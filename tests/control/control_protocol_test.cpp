#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "standcal/control/control_protocol.hpp"

using namespace standcal;
using namespace standcal::control;

TEST_CASE("ParseFlatJsonObject accepts flat JSON objects") {
  Result<FlatJsonObject> o = ParseFlatJsonObject(
      " { \"a\" : \"x\\\"y\\\\z\\n\\u00e9\\ud83d\\ude00\", \"n\":-1.5e3,\"t\":true,\"f\":false,\"z\":null } ");
  REQUIRE(o.ok());
  REQUIRE(o->members.size() == 5);
  CHECK(o->Find("a")->string == "x\"y\\z\n\xc3\xa9\xf0\x9f\x98\x80");
  CHECK(o->Find("n")->number == -1500);
  CHECK(o->Find("t")->boolean);
  CHECK(o->Find("f")->type == JsonValue::Type::kBool);
  CHECK(o->Find("z")->type == JsonValue::Type::kNull);
  CHECK(o->Find("missing") == nullptr);
  CHECK(ParseFlatJsonObject("{}").ok());
  CHECK(ParseFlatJsonObject("{\"k\":\"caf\xc3\xa9\"}").ok());  // raw UTF-8
}

TEST_CASE("ParseFlatJsonObject rejects everything else") {
  const char* bad[] = {
      "",                          // empty
      "status",                    // not JSON
      "[\"status\"]",              // not an object
      "{\"cmd\":\"status\"",       // unterminated
      "{\"cmd\":\"status\"}x",     // trailing bytes
      "{\"cmd\":\"status\"}{}",    // two objects
      "{\"a\":{\"b\":1}}",         // nested object
      "{\"a\":[1]}",               // array value
      "{\"a\":1,\"a\":2}",         // duplicate key
      "{\"a\":01}",                // leading zero
      "{\"a\":1.}",                // bad fraction
      "{\"a\":-}",                 // bad number
      "{\"a\":1e999}",             // overflow
      "{\"a\":+1}",                // plus sign
      "{\"a\":tru}",               // bad literal
      "{\"a\":\"x\ty\"}",          // raw control character
      "{\"a\":\"\\x\"}",           // bad escape
      "{\"a\":\"\\u12\"}",         // short \u
      "{\"a\":\"\\ud800\"}",       // lone surrogate
      "{\"a\":\"\\u0000\"}",       // NUL
      "{\"a\":\"\xff\"}",          // invalid UTF-8
      "{\"a\":\"\xc0\xaf\"}",      // overlong UTF-8
      "{\"a\":\"\xed\xa0\x80\"}",  // UTF-8 surrogate
      "{a:1}",                     // unquoted key
      "{\"a\" 1}",                 // missing colon
      "{\"a\":1,}",                // trailing comma
      "{'a':1}",                   // single quotes
  };
  for (const char* text : bad) {
    INFO(text);
    Result<FlatJsonObject> o = ParseFlatJsonObject(text);
    CHECK_FALSE(o.ok());
    if (!o.ok()) CHECK(o.error().code == Error::Code::kProtocol);
  }
  CHECK_FALSE(ParseFlatJsonObject(std::string_view("{\"a\":\"\0\"}", 9)).ok());  // embedded NUL
  const std::string big = "{\"a\":\"" + std::string(5000, 'x') + "\"}";
  Result<FlatJsonObject> too_big = ParseFlatJsonObject(big, 4096);
  REQUIRE_FALSE(too_big.ok());
  CHECK(too_big.error().message.find("longer than 4096") != std::string::npos);
}

TEST_CASE("ParseControlRequest: the five commands, strictly") {
  CHECK(ParseControlRequest("{\"cmd\":\"status\"}")->kind == ControlCommandKind::kStatus);
  CHECK(ParseControlRequest("{\"cmd\":\"pause\"}")->kind == ControlCommandKind::kPause);
  CHECK(ParseControlRequest("{\"cmd\":\"resume\"}")->kind == ControlCommandKind::kResume);
  CHECK(ParseControlRequest("{\"cmd\":\"report\"}")->kind == ControlCommandKind::kReport);
  Result<ControlRequest> abort = ParseControlRequest("{\"cmd\":\"abort\",\"reason\":\"block loose\"}");
  REQUIRE(abort.ok());
  CHECK(abort->kind == ControlCommandKind::kAbort);
  CHECK(abort->reason == "block loose");

  auto message = [](const char* line) {
    Result<ControlRequest> r = ParseControlRequest(line);
    return r.ok() ? std::string("accepted") : r.error().message;
  };
  CHECK(message("{\"cmd\":\"stats\"}").find("unknown cmd 'stats'") != std::string::npos);
  CHECK(message("{\"cmd\":\"STATUS\"}").find("unknown cmd") != std::string::npos);
  CHECK(message("{}").find("missing \"cmd\"") != std::string::npos);
  CHECK(message("{\"cmd\":1}").find("must be a string") != std::string::npos);
  CHECK(message("{\"cmd\":\"status\",\"x\":1}").find("unknown key") != std::string::npos);
  CHECK(message("{\"cmd\":\"status\",\"reason\":\"r\"}").find("only accepted") != std::string::npos);
  const std::string long_reason = "{\"cmd\":\"abort\",\"reason\":\"" + std::string(kMaxReasonBytes + 1, 'r') + "\"}";
  CHECK_FALSE(ParseControlRequest(long_reason).ok());
}

TEST_CASE("ParseControlRequest survives random and mutated input") {
  // Not a replacement for the fuzzer, but it runs on every build.
  std::mt19937_64 rng(12345);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 64);
  const std::string seeds[] = {"{\"cmd\":\"status\"}", "{\"cmd\":\"abort\",\"reason\":\"x\\u00e9\"}",
                               "{\"a\":-1.5e-3,\"b\":true,\"c\":null}"};
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string s;
    if (i % 2) {
      for (int k = len(rng); k > 0; --k) s += static_cast<char>(byte(rng));
    } else {
      s = seeds[i % 3];
      for (int k = 1 + i % 4; k > 0; --k) {
        const std::size_t at = static_cast<std::size_t>(byte(rng)) % (s.size() + 1);
        switch (byte(rng) % 3) {
          case 0:
            s.insert(at, 1, static_cast<char>(byte(rng)));
            break;
          case 1:
            if (at < s.size()) s.erase(at, 1);
            break;
          default:
            if (at < s.size()) s[at] = static_cast<char>(byte(rng));
        }
      }
    }
    Result<ControlRequest> r = ParseControlRequest(s);
    if (r.ok())
      ++accepted;
    else
      CHECK_FALSE(r.error().message.empty());
  }
  CHECK(accepted < 20000);
}

TEST_CASE("FlatJsonWriter output parses back exactly") {
  const double third = 1.0 / 3.0;
  std::string text = FlatJsonWriter()
                         .Add("s", "quote\" backslash\\ newline\n tab\t bell\x07 é")
                         .Add("d", third)
                         .Add("nan", std::nan(""))
                         .Add("inf", HUGE_VAL)
                         .Add("i", int64_t{-42})
                         .Add("u", uint64_t{18446744073709551615ull})
                         .Add("b", true)
                         .AddNull("z")
                         .str();
  CHECK(text.find('\n') == std::string::npos);  // one line
  Result<FlatJsonObject> o = ParseFlatJsonObject(text);
  REQUIRE(o.ok());
  CHECK(o->Find("s")->string == "quote\" backslash\\ newline\n tab\t bell\x07 é");
  CHECK(o->Find("d")->number == third);  // 17 digits: exact
  CHECK(o->Find("nan")->type == JsonValue::Type::kNull);
  CHECK(o->Find("inf")->type == JsonValue::Type::kNull);
  CHECK(o->Find("i")->number == -42);
  CHECK(o->Find("b")->boolean);
}

TEST_CASE("Status and queued replies are flat JSON with the documented keys") {
  StatusSnapshot s;
  s.run_id = "r1";
  s.phase = RunPhase::kMeasuring;
  s.position = 3;
  s.positions_total = 40;
  s.eta_s = 1234.5;
  s.accel_spread[1] = 2e-5;
  s.turntable.errors = 7;
  s.block.frames_bad_crc = 2;
  s.last_error = "modbus: timeout";
  Result<FlatJsonObject> o = ParseFlatJsonObject(FormatStatusReply(s));
  REQUIRE(o.ok());
  CHECK(o->Find("ok")->boolean);
  CHECK(o->Find("phase")->string == "measuring");
  CHECK(o->Find("position")->number == 3);
  CHECK(o->Find("positions_total")->number == 40);
  CHECK(o->Find("eta_s")->number == 1234.5);
  CHECK(o->Find("a2_spread")->number == 2e-5);
  CHECK(o->Find("a1_spread")->type == JsonValue::Type::kNull);  // NaN: not known yet
  CHECK(o->Find("turntable_errors")->number == 7);
  CHECK(o->Find("block_frames_bad_crc")->number == 2);
  CHECK(o->Find("last_error")->string == "modbus: timeout");

  Result<FlatJsonObject> q = ParseFlatJsonObject(FormatQueuedReply(ControlCommandKind::kPause, s));
  REQUIRE(q.ok());
  CHECK(q->Find("queued")->boolean);
  CHECK(q->Find("cmd")->string == "pause");
  CHECK(q->Find("run_id")->string == s.run_id);  // the operator sees which run took it
  Result<FlatJsonObject> e = ParseFlatJsonObject(FormatErrorReply("bad \"thing\""));
  REQUIRE(e.ok());
  CHECK_FALSE(e->Find("ok")->boolean);
  CHECK(e->Find("error")->string == "bad \"thing\"");
}

namespace {
// The message a refused line gets, or "accepted".
std::string RefusalOf(const std::string& line, std::size_t max_bytes = 4096) {
  Result<ControlRequest> r = ParseControlRequest(line, max_bytes);
  return r.ok() ? std::string("accepted") : r.error().message;
}
bool PrintableAscii(const std::string& s) {
  for (char c : s)
    if (c < 0x20 || c > 0x7E) return false;
  return !s.empty();
}
bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("ParseControlRequest: a value of the wrong type names the key and what it must be") {
  CHECK(Has(RefusalOf("{\"cmd\":null}"), "\"cmd\" must be a string"));
  CHECK(Has(RefusalOf("{\"cmd\":true}"), "\"cmd\" must be a string"));
  CHECK(Has(RefusalOf("{\"cmd\":7}"), "\"cmd\" must be a string"));
  CHECK(Has(RefusalOf("{\"cmd\":\"abort\",\"reason\":5}"), "\"reason\" must be a string"));
  CHECK(Has(RefusalOf("{\"cmd\":\"pause\",\"reason\":null}"), "\"reason\" must be a string"));
  CHECK(Has(RefusalOf("{\"cmd\":\"submit\",\"config\":true}"), "\"config\" must be an absolute path"));
  CHECK(Has(RefusalOf("{\"cmd\":\"submit\",\"config\":42}"), "\"config\" must be an absolute path"));
  CHECK(
      Has(RefusalOf("{\"cmd\":\"submit\",\"config\":\"/a.yaml\",\"repeat\":\"3\"}"), "\"repeat\" must be an integer"));
  CHECK(Has(RefusalOf("{\"cmd\":\"submit\",\"config\":\"/a.yaml\",\"repeat\":null}"), "\"repeat\" must be an integer"));
  CHECK(Has(RefusalOf("{\"cmd\":\"cancel\",\"id\":\"7\"}"), "\"id\" must be an integer >= 1"));
  CHECK(Has(RefusalOf("{\"cmd\":\"cancel\",\"id\":true}"), "\"id\" must be an integer >= 1"));
  CHECK(Has(RefusalOf("{\"cmd\":\"cancel\",\"id\":2.5}"), "\"id\" must be an integer >= 1"));
  CHECK(Has(RefusalOf("{\"cmd\":\"cancel\",\"id\":-3}"), "\"id\" must be an integer >= 1"));
  // Integers however spelled are numbers: 7, 7.0 and 7e0 are the same id.
  for (const char* id : {"7", "7.0", "7e0"}) {
    Result<ControlRequest> r = ParseControlRequest(std::string("{\"cmd\":\"cancel\",\"id\":") + id + "}");
    REQUIRE(r.ok());
    CHECK(r->item_id == 7);
  }
  // An array or object where a string belongs is nesting, refused as such.
  CHECK(Has(RefusalOf("{\"cmd\":[\"status\"]}"), "nested objects and arrays are not accepted (at key \"cmd\")"));
  CHECK(Has(RefusalOf("{\"cmd\":{\"name\":\"status\"}}"), "nested objects and arrays are not accepted"));
  // Not an object at all.
  CHECK(Has(RefusalOf("[\"status\"]"), "expected one JSON object"));
  CHECK(Has(RefusalOf("\"status\""), "expected one JSON object"));
  CHECK(Has(RefusalOf("42"), "expected one JSON object"));
  CHECK(Has(RefusalOf("null"), "expected one JSON object"));
}

TEST_CASE("ParseFlatJsonObject: deep nesting is refused at its first level, without recursion") {
  // Far past any stack a recursive reader would survive, with a limit that lets it through to the parser.
  const std::size_t depth = 200000;
  const std::string deep_array = std::string(depth, '[') + std::string(depth, ']');
  const std::string deep_value = "{\"cmd\":" + std::string(depth, '[') + std::string(depth, ']') + "}";
  std::string deep_objects = "{\"cmd\":\"status\",\"a\":";
  for (std::size_t i = 0; i < depth / 10; ++i) deep_objects += "{\"a\":";
  const std::size_t no_limit = 1 << 24;
  CHECK(Has(RefusalOf(deep_array, no_limit), "expected one JSON object {...}, not an array"));
  CHECK(Has(RefusalOf(deep_value, no_limit), "nested objects and arrays are not accepted (at key \"cmd\")"));
  CHECK(Has(RefusalOf(deep_objects, no_limit), "nested objects and arrays are not accepted (at key \"a\")"));
  CHECK(Has(RefusalOf("{\"a\":{\"b\":{\"c\":1}}}"), "nested objects and arrays are not accepted (at key \"a\")"));
  // With the socket's limit, the size is what is refused, before any parsing.
  CHECK(Has(RefusalOf(deep_value), "request longer than 4096 bytes"));
}

TEST_CASE("ParseFlatJsonObject: errors say where and why, in printable ASCII") {
  struct Case {
    std::string line, says;
  };
  const Case cases[] = {
      {"", "malformed request at byte 0: "},
      {"{\"cmd\":\"status\"", "malformed request at byte 15: "},
      {"{\"cmd\":\"status\"}x", "expected end of input"},
      {"{\"a\":tru}", "invalid literal"},
      {"{\"a\":1.}", "expected digit after '.'"},
      {"{\"a\":1e999}", "number out of range"},
      {"{\"a\":\"x\ty\"}", "control character U+0009"},
      {"{\"a\":\"\\ud800\"}", "surrogate"},
      {"{\"a\":\"\xff\"}", "ill-formed UTF-8"},
      {"{\"a\":\"\\u0000\"}", "NUL character in string"},
      {"{\"a\":1,\"a\":2}", "duplicate key \"a\""},
      {"\xEF\xBB\xBF{\"cmd\":\"status\"}", "byte-order mark"},
      {"{\"cmd\":\"" + std::string(3000, 'x') + "\xc3\x28\"}", "ill-formed UTF-8"},
  };
  for (const Case& c : cases) {
    INFO(c.line.substr(0, 60));
    const std::string message = RefusalOf(c.line);
    CHECK(Has(message, c.says));
    CHECK(Has(message, "malformed request"));
    CHECK(PrintableAscii(message));
    CHECK(message.size() <= 300);  // the bytes read are not echoed back
  }
}

TEST_CASE("Replies: the exact bytes a client reads") {
  // One compact line, "ok" first (the server counts refusals by that prefix), members in the order written.
  CHECK(FormatErrorReply("bad \"thing\"") == "{\"ok\":false,\"error\":\"bad \\\"thing\\\"\"}");
  StatusSnapshot s;
  s.run_id = "r1";
  s.phase = RunPhase::kPaused;
  s.last_report_dir = "/var/lib/standcal/runs/r1";
  CHECK(FormatQueuedReply(ControlCommandKind::kReport, s) ==
        "{\"ok\":true,\"cmd\":\"report\",\"queued\":true,\"run_id\":\"r1\",\"phase\":\"paused\","
        "\"last_report_dir\":\"/var/lib/standcal/runs/r1\"}");
  // Whole doubles without a fraction, others exact and short, unknown as null; integers of any size exact.
  CHECK(FlatJsonWriter()
            .Add("whole", 90.0)
            .Add("half", -0.5)
            .Add("tiny", 2e-5)
            .Add("negative_zero", -0.0)
            .Add("nan", std::nan(""))
            .Add("big", uint64_t{18446744073709551615ull})
            .Add("n", -7)
            .str() ==
        "{\"whole\":90,\"half\":-0.5,\"tiny\":2e-05,\"negative_zero\":-0.0,\"nan\":null,"
        "\"big\":18446744073709551615,\"n\":-7}");
  // Control characters escaped, UTF-8 as is, bytes that are not UTF-8 as U+FFFD: always valid JSON.
  const std::string text = FlatJsonWriter().Add("s", "a\nb\x01 \xc3\xa9 \xff").str();
  CHECK(text == "{\"s\":\"a\\nb\\u0001 \xc3\xa9 \xef\xbf\xbd\"}");
  Result<FlatJsonObject> back = ParseFlatJsonObject(text);
  REQUIRE(back.ok());
  CHECK(back->Find("s")->string == "a\nb\x01 \xc3\xa9 \xef\xbf\xbd");
  // The status reply keeps its documented keys in their documented order (docs/daemon.md §3).
  const std::string status = FormatStatusReply(s);
  CHECK(status.rfind("{\"ok\":true,\"cmd\":\"status\",\"run_id\":\"r1\",\"phase\":\"paused\",\"position\":0,", 0) == 0);
  CHECK(Has(status, "\"eta_s\":null,"));
  CHECK(status.back() == '}');
  CHECK(status.find('\n') == std::string::npos);
}
