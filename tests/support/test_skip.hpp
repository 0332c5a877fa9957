#pragma once
// A test whose prerequisite is missing is a reported skip, never a pass:
// the process exits with 77, which ctest shows as "Not Run" (Skipped) for
// tests registered with SKIP_RETURN_CODE 77 (every catch_discover_tests of
// this project). Each ctest case runs one test case, so nothing else is lost.
#include <cstdio>
#include <cstdlib>

namespace standcal::testing {

[[noreturn]] inline void SkipTest(const char* why) {
  std::fprintf(stderr, "SKIPPED: %s\n", why);
  std::fflush(stderr);
  std::fflush(stdout);
  std::_Exit(77);
}

}  // namespace standcal::testing
