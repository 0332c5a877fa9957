#pragma once
// A small text file written whole or not at all (temporary file + rename).
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::store {

Status WriteTextFile(const std::string& path, const std::string& text);

}  // namespace standcal::store
