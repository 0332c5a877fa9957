#include "standcal/config/atomic_file.hpp"

#include "standcal/common/atomic_file.hpp"

namespace standcal::config {

std::string WriteFileAtomically(const std::string& path, const std::string& content) {
  const Status s = standcal::WriteFileAtomically(path, content);
  return s.ok() ? std::string() : s.error().message;
}

}  // namespace standcal::config
