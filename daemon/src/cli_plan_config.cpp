#include "standcal/daemon/config_file.hpp"

namespace standcal::daemon {

void RejectUnknownTopLevelKeys(const config::Section& root) {
  root.RejectUnknownKeys({"grid", "mounting", "bounds", "convention", "sigma", "solver", "plan",
                          "coarse", "hardware", "turntable", "block", "checks", "run", "store",
<<<<<<< HEAD
                          "control", "report", "simulator", "metadata", "verify"});
=======
                          "control", "queue", "report", "simulator", "metadata"});
>>>>>>> queue
}

}  // namespace standcal::daemon
