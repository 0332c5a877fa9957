#pragma once
// The atomic whole-file write (standcal/common/atomic_file.hpp) for callers
// that take the error as words: new code calls standcal::WriteFileAtomically,
// which returns a Status.
#include <string>

namespace standcal::config {

// Returns "" or the error, naming the file and the failed step.
[[nodiscard]] std::string WriteFileAtomically(const std::string& path, const std::string& content);

}  // namespace standcal::config
