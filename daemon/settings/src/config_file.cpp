#include "standcal/settings/config_file.hpp"

namespace standcal::settings {

void RejectUnknownTopLevelKeys(const config::Section& root) {
  root.RejectUnknownKeys({"grid",     "mounting",  "bounds",   "convention", "sigma",    "solver", "plan",    "coarse",
                          "hardware", "turntable", "block",    "checks",     "run",      "store",  "control", "queue",
                          "report",   "simulator", "metadata", "verify",     "accuracy", "blocks"});
}

}  // namespace standcal::settings
