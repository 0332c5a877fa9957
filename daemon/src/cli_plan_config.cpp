#include "standcal/daemon/config_file.hpp"

namespace standcal::daemon {

void RejectUnknownTopLevelKeys(const config::Section& root) {
  root.RejectUnknownKeys({"grid", "mounting", "bounds", "convention", "sigma", "solver", "plan",
                          "coarse", "hardware", "turntable", "block", "checks", "run", "store",
                          "control", "report", "simulator", "metadata", "accuracy"});
}

}  // namespace standcal::daemon
