#pragma once
// SHA-256 (FIPS 180-4), used to identify the exact configuration text a run was
// made with. A small self-contained implementation: the project links no crypto
// library, and this is an identifier, not a security boundary.
#include <string>
#include <string_view>

namespace standcal::store {

// Lower-case hex digest of `data` (64 characters).
std::string Sha256Hex(std::string_view data);

}  // namespace standcal::store
