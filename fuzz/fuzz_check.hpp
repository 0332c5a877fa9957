#pragma once
// Shared by the libFuzzer targets: CHECK (a violated property is a crash, so
// libFuzzer keeps the input) and Guarded (a config loader may throw only
// config::ConfigError, and its message must name the file).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "standcal/config/section.hpp"

#define CHECK(cond)                \
  do {                             \
    if (!(cond)) __builtin_trap(); \
  } while (0)

namespace fuzzcheck {

// Runs one loader on text loaded as `file`; anything but a ConfigError naming
// that file aborts.
template <typename F>
void Guarded(const char* what, F&& f, const char* file = "fuzz.yaml") {
  try {
    f();
  } catch (const standcal::config::ConfigError& e) {
    const std::string msg = e.what();
    CHECK(msg.rfind(std::string(file) + ": key '", 0) == 0);
    CHECK(e.file() == file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: exception other than ConfigError: %s\n", what, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "%s: non-standard exception\n", what);
    std::abort();
  }
}

}  // namespace fuzzcheck
