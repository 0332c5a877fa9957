#include "standcal/settings/verify_options.hpp"

namespace standcal::settings {

VerifyOptions VerifyOptions::FromYaml(const config::Section& verify) {
  verify.RejectUnknownKeys({"positions"});
  VerifyOptions o;
  o.positions = int(verify.Integer("positions", o.positions, 0, kMaxPositions));
  return o;
}

}  // namespace standcal::settings
