#pragma once
// A small text file written whole or not at all: standcal::WriteFileAtomically
// (standcal/common/atomic_file.hpp) under the name the run's parts know.
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::store {

[[nodiscard]] Status WriteTextFile(const std::string& path, const std::string& text);

}  // namespace standcal::store
