// Status flags as expressions over named bits (drivers/status_expression.hpp,
// docs/protocols.md §5 "status_flags"): parsing, evaluation over several
// words, and the simulator's inverse (Assign) that writes per-axis bits.
#include <catch2/catch.hpp>

#include <map>
#include <string>

#include "standcal/drivers/status_expression.hpp"

using namespace standcal::drivers;

namespace {
StatusExpression Parse(const std::string& text, const std::map<std::string, StatusAtom>& bits = {}) {
  std::string error;
  auto e = StatusExpression::Parse(text, bits, &error);
  INFO(text << ": " << error);
  REQUIRE(e);
  return *e;
}
std::string ParseError(const std::string& text, const std::map<std::string, StatusAtom>& bits = {}) {
  std::string error;
  auto e = StatusExpression::Parse(text, bits, &error);
  CHECK_FALSE(e);
  return error;
}
}  // namespace

TEST_CASE("status expressions: 'moving' = bit 0 OR bit 1, 'in position' = bit 2 AND bit 3", "[status_expression]") {
  const StatusExpression moving = Parse("any(0, 1)");
  const StatusExpression in_position = Parse("all(2, 3)");
  auto words = [](double w) { return std::map<std::string, double>{{"status", w}}; };
  CHECK_FALSE(moving.Eval(words(0)));
  CHECK(moving.Eval(words(1)));  // the outer axis still turns
  CHECK(moving.Eval(words(2)));  // the inner axis alone: "moving" too (the bug a one-bit flag had)
  CHECK(moving.Eval(words(3)));
  CHECK_FALSE(in_position.Eval(words(4)));  // only one axis in position
  CHECK_FALSE(in_position.Eval(words(8)));
  CHECK(in_position.Eval(words(12)));
  CHECK(Parse("not(4)").Eval(words(0)));
  CHECK_FALSE(Parse("not(4)").Eval(words(16)));
  CHECK(Parse("all(any(0, 1), not(5))").Eval(words(2)));
  CHECK_FALSE(Parse("all(any(0, 1), not(5))").Eval(words(34)));
  CHECK(moving.Text() == "any(status.0, status.1)");
}

TEST_CASE("status expressions: named bits, words of several replies, per-axis words and token flags",
          "[status_expression]") {
  const std::map<std::string, StatusAtom> bits = {
      {"a_moving", {"motion", 0, 0}}, {"b_moving", {"motion", 1, 1}}, {"drive_off", {"status", 7, -1}}};
  const auto moving = Parse("any(a_moving, b_moving)", bits);
  CHECK(moving.Eval({{"motion", 2}}));
  CHECK_FALSE(moving.Eval({{"motion", 0}, {"status", 3}}));
  const auto enabled = Parse(" not( drive_off ) ", bits);
  CHECK(enabled.Eval({{"status", 0}}));
  CHECK_FALSE(enabled.Eval({{"status", 128}}));
  // WORD.N and WORD.FLAG (a tokens word's flag: moving is bit 1).
  const auto per_axis = Parse("all(alpha.axis.2, beta.axis.2)");
  CHECK(per_axis.Eval({{"alpha.axis", 4}, {"beta.axis", 5}}));
  CHECK_FALSE(per_axis.Eval({{"alpha.axis", 4}, {"beta.axis", 1}}));
  CHECK_FALSE(per_axis.Eval({{"alpha.axis", 4}}));  // a word not read is 0
  const auto tokens = Parse("any(alpha.motion.moving, beta.motion.moving)");
  CHECK(tokens.Eval({{"alpha.motion", 0}, {"beta.motion", 2}}));
  CHECK(tokens.args[0].atom.axis == 0);
  CHECK(tokens.args[1].atom.axis == 1);
  std::set<std::string> w;
  tokens.Words(w);
  CHECK(w == std::set<std::string>{"alpha.motion", "beta.motion"});
}

TEST_CASE("status expressions: what cannot be parsed is refused with the place and what is allowed",
          "[status_expression]") {
  CHECK_THAT(ParseError("any(0, 1"), Catch::Contains("expected ',' or ')'"));
  CHECK_THAT(ParseError("or(0, 1)"), Catch::Contains("unknown function or(") && Catch::Contains("any(...)"));
  CHECK_THAT(ParseError("a_moving"), Catch::Contains("unknown bit 'a_moving'") && Catch::Contains("bits:"));
  CHECK_THAT(ParseError("a_movin", {{"a_moving", {}}}), Catch::Contains("bits: has a_moving"));
  CHECK_THAT(ParseError("not(0, 1)"), Catch::Contains("not(...) takes one argument"));
  CHECK_THAT(ParseError("axis.sideways"), Catch::Contains("a bit number (0..63) or a tokens flag"));
  CHECK_THAT(ParseError("0 1"), Catch::Contains("unexpected '1'"));
  CHECK_THAT(ParseError(""), Catch::Contains("expected a bit"));
  CHECK_THAT(ParseError("any()"), Catch::Contains("expected a bit"));
}

TEST_CASE("status expressions: the simulator writes the bits so each flag reads as the stand's state, per axis",
          "[status_expression]") {
  const std::map<std::string, StatusAtom> bits = {{"a_moving", {"status", 0, 0}},
                                                  {"b_moving", {"status", 1, 1}},
                                                  {"a_inpos", {"status", 2, 0}},
                                                  {"b_inpos", {"status", 3, 1}}};
  const auto moving = Parse("any(a_moving, b_moving)", bits);
  const auto in_position = Parse("all(a_inpos, b_inpos)", bits);
  std::map<std::string, double> words;
  // Alpha arrived, beta still turning.
  moving.Assign(true, {false, true}, words);
  in_position.Assign(false, {true, false}, words);
  CHECK(words["status"] == 2 + 4);
  CHECK(moving.Eval(words));
  CHECK_FALSE(in_position.Eval(words));
  // Both arrived.
  moving.Assign(false, {false, false}, words);
  in_position.Assign(true, {true, true}, words);
  CHECK(words["status"] == 4 + 8);
  CHECK(in_position.Eval(words));
  // not(): the bit carries the opposite; a bit of no axis the global value.
  const auto enabled = Parse("not(7)");
  enabled.Assign(true, {true, true}, words);
  CHECK(words["status"] == 12);
  enabled.Assign(false, {false, false}, words);
  CHECK(words["status"] == 12 + 128);
  CHECK_FALSE(enabled.Eval(words));
}
