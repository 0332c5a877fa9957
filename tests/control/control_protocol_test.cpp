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
