#pragma once
// Whole-file writes that readers see complete or not at all: the text goes to
// PATH.tmp, is fsync'ed and renamed over PATH, so a crash or a full disk
// leaves the earlier file (if any) intact and never half a file.
#include <string>

namespace standcal::config {

// Returns "" or the error, naming the file.
std::string WriteFileAtomically(const std::string& path, const std::string& content);

}  // namespace standcal::config
