#pragma once
// Numbers in error messages, written the same way by every driver. Internal.
#include <sstream>
#include <string>

#include "standcal/drivers/turntable.hpp"

namespace standcal::drivers::detail {

// `decimals` digits after the point: "0.001000".
inline std::string FixedText(double v, int decimals) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << v;
  return s.str();
}
// `digits` significant digits, the shortest form: "1e-05", "36000".
inline std::string ShortText(double v, int digits) {
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}
// "(12.5000, 270.2500) deg"
inline std::string AnglesText(const AnglePair& a) {
  return "(" + FixedText(a.alpha_deg, 4) + ", " + FixedText(a.beta_deg, 4) + ") deg";
}

}  // namespace standcal::drivers::detail
