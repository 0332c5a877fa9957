// The `standcal` command line over the real binary: `standcal --help` lists
// every command, each command's --help / -h exits 0 with a synopsis naming
// every option it defines, unknown arguments are usage errors naming them, and
// the README's command list is the set of commands the binary defines.
#include <unistd.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_util.hpp"

namespace fs = std::filesystem;

namespace {

struct Output {
  int code = -1;
  std::string out, err;
};

// `standcal ARGS` with its standard output and error.
Output Standcal(const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("standcal-cli-help-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Output o;
  o.code = cli_test::RunStandcal(args + " > " + (dir / "out").string() + " 2> " + (dir / "err").string());
  o.out = cli_test::ReadAll((dir / "out").string());
  o.err = cli_test::ReadAll((dir / "err").string());
  fs::remove_all(dir);
  return o;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The lines of the section headed `heading` ("Commands:"), up to a blank line.
std::vector<std::string> Section(const std::string& help, const std::string& heading) {
  std::vector<std::string> out;
  bool in = false;
  for (const std::string& line : Lines(help)) {
    if (in && line.empty()) break;
    if (in) out.push_back(line);
    in = in || line == heading;
  }
  return out;
}

// The commands `standcal --help` lists, "queue pause" for a subcommand: the
// lower-case words that start a line of its command list.
// The first group of `pattern` on each line of the help's section `heading`
// that matches it.
std::vector<std::string> FirstGroups(const std::string& help, const std::string& heading, const std::regex& pattern) {
  std::vector<std::string> out;
  for (const std::string& line : Section(help, heading)) {
    std::smatch m;
    if (std::regex_search(line, m, pattern)) out.push_back(m[1].str());
  }
  return out;
}

std::vector<std::string> ListedCommands(const std::string& help) {
  static const std::regex command("^  ([a-z][a-z-]*(?: [a-z][a-z-]*)*)(?: |$)");
  return FirstGroups(help, "Commands:", command);
}

// The options of a command's help (its "Options:" section, not the options
// it accepts and ignores), --help excepted.
std::vector<std::string> Options(const std::string& help) {
  static const std::regex option("^  (?:-[a-z],)?(--[a-z][a-z-]*)");
  std::vector<std::string> out = FirstGroups(help, "Options:", option);
  out.erase(std::remove(out.begin(), out.end(), "--help"), out.end());
  return out;
}

std::vector<std::string> OptionsIn(const std::string& text) {
  static const std::regex option("(^|[^a-z-])(--[a-z][a-z-]*)");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), option); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[2].str());
  return out;
}

std::string TopLevel(const std::string& command) { return command.substr(0, command.find(' ')); }

// The README's command list: the ```sh block under "## Running a calibration".
std::vector<std::string> ReadmeCommandList(const std::string& readme) {
  std::vector<std::string> out;
  bool heading = false, block = false;
  for (const std::string& line : Lines(readme)) {
    if (line == "## Running a calibration") heading = true;
    if (!heading) continue;
    if (block && line.rfind("```", 0) == 0) break;
    if (block && line.rfind("standcal ", 0) == 0) out.push_back(line);
    block = block || line == "```sh";
  }
  return out;
}

}  // namespace

TEST_CASE("standcal --help lists every command and each one's --help and -h print its usage", "[apps][cli]") {
  const Output top = Standcal("--help");
  REQUIRE(top.code == 0);
  CHECK_THAT(top.out, Catch::StartsWith("standcal ") && Catch::Contains("usage: standcal COMMAND"));
  const std::vector<std::string> commands = ListedCommands(top.out);
  REQUIRE(commands.size() >= 15);
  for (const char* expected :
       {"plan", "run", "daemon", "status", "pause", "resume", "abort", "submit", "queue", "queue pause", "queue resume",
        "cancel", "report", "calibration", "apply", "history", "version"})
    CHECK(std::count(commands.begin(), commands.end(), expected) == 1);
  CHECK(Standcal("-h").out == top.out);
  CHECK(Standcal("help").out == top.out);
  for (const std::string& command : commands) {
    INFO("standcal " << command << " --help");
    const Output help = Standcal(command + " --help");
    CHECK(help.code == 0);
    CHECK(help.err.empty());
    const std::vector<std::string> lines = Lines(help.out);
    REQUIRE(!lines.empty());
    const std::string& usage = lines.front();
    CHECK_THAT(usage, Catch::StartsWith("usage: standcal " + command));
    // The synopsis names every option the command defines, and only those.
    const std::vector<std::string> defined = Options(help.out);
    const std::vector<std::string> named = OptionsIn(usage);
    for (const std::string& option : defined) CHECK(std::count(named.begin(), named.end(), option) >= 1);
    for (const std::string& option : named) CHECK(std::count(defined.begin(), defined.end(), option) == 1);
    // Its line in `standcal --help` is the same synopsis.
    CHECK_THAT(top.out, Catch::Contains("\n  " + usage.substr(std::string("usage: standcal ").size()) + "\n"));
    CHECK(Standcal(command + " -h").out == help.out);
  }
}

TEST_CASE("standcal plan --help shows the solvers, and --solver takes exactly those", "[apps][cli]") {
  const Output help = Standcal("plan --help");
  REQUIRE(help.code == 0);
  CHECK_THAT(help.out, Catch::Contains("--solver fast|clp|ipopt"));
  const Output bad = Standcal("plan --config x.yaml --out out --solver simplex");
  CHECK(bad.code == 2);
  CHECK_THAT(bad.err, Catch::Contains("--solver: expected fast, clp or ipopt, got 'simplex'"));
}

TEST_CASE("unknown commands, options and arguments are usage errors that name them", "[apps][cli]") {
  const Output none = Standcal("");
  CHECK(none.code == 2);
  CHECK_THAT(none.err, Catch::Contains("usage: standcal COMMAND"));
  const Output unknown = Standcal("frobnicate");
  CHECK(unknown.code == 2);
  CHECK_THAT(unknown.err, Catch::Contains("unknown command 'frobnicate'"));
  for (const std::string& command : ListedCommands(Standcal("--help").out)) {
    INFO("standcal " << command << " --no-such-option");
    const Output bad = Standcal(command + " --no-such-option");
    CHECK(bad.code == 2);
    CHECK_THAT(bad.err, Catch::Contains("standcal " + command + ": ") && Catch::Contains("'--no-such-option'") &&
                            Catch::Contains("usage: standcal " + command));
    CHECK(bad.out.empty());
  }
  const Output value = Standcal("run --config");
  CHECK(value.code == 2);
  CHECK_THAT(value.err, Catch::Contains("--config needs a value"));
  const Output once = Standcal("run --once");
  CHECK(once.code == 2);
  CHECK_THAT(once.err, Catch::Contains("--once is an option of `standcal daemon`"));
  CHECK(Standcal("status extra --socket /nonexistent/x.sock").code == 2);
}

TEST_CASE("the README's command list is the set of commands standcal defines", "[apps][cli]") {
  const std::string readme = cli_test::ReadAll(std::string(STANDCAL_SOURCE_DIR) + "/README.md");
  const std::vector<std::string> list = ReadmeCommandList(readme);
  REQUIRE(!list.empty());
  const std::vector<std::string> listed = ListedCommands(Standcal("--help").out);
  std::set<std::string> defined;
  for (const std::string& c : listed) defined.insert(TopLevel(c));
  // "standcal pause | resume | abort --data-dir DIR" names three commands.
  static const std::regex alternatives("^standcal ([a-z-]+)((?: \\| [a-z-]+)*)");
  std::set<std::string> in_readme;
  for (const std::string& line : list) {
    INFO("README: " << line);
    std::smatch m;
    REQUIRE(std::regex_search(line, m, alternatives));
    in_readme.insert(m[1].str());
    std::istringstream more(m[2].str());
    for (std::string word; more >> word;)
      if (word != "|") in_readme.insert(word);
    // Its options are the command's (the longest defined command the line starts with).
    std::string command = m[1].str();
    for (const std::string& c : listed)
      if (c.size() > command.size() && (line + " ").rfind("standcal " + c + " ", 0) == 0) command = c;
    const std::vector<std::string> options = Options(Standcal(command + " --help").out);
    for (const std::string& option : OptionsIn(line.substr(0, line.find('#'))))
      CHECK(std::count(options.begin(), options.end(), option) == 1);
  }
  CHECK(in_readme == defined);
  // Every `standcal WORD` elsewhere in the README names a command too.
  static const std::regex mention("(?:`|bin/)standcal ([a-z][a-z-]*)");
  for (auto it = std::sregex_iterator(readme.begin(), readme.end(), mention); it != std::sregex_iterator(); ++it) {
    INFO("README mentions `standcal " << (*it)[1].str() << "`");
    CHECK(defined.count((*it)[1].str()) == 1);
  }
}
