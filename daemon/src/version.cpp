#include "standcal/version.hpp"

namespace standcal::daemon {
const char* SoftwareVersion() { return standcal::kVersion; }
}  // namespace standcal::daemon
