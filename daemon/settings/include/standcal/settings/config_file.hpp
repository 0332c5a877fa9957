#pragma once
// The top level of a standcal configuration file: which sections exist.
// Each section's owner parses it (PlanOptions, TurntableOptions, ...); this
// only makes sure that a misspelt section name is an error, not ignored.
#include "standcal/config/section.hpp"

namespace standcal::settings {

void RejectUnknownTopLevelKeys(const config::Section& root);

}  // namespace standcal::settings
