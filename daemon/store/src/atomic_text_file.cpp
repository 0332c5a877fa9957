#include "standcal/store/atomic_text_file.hpp"

#include "standcal/common/atomic_file.hpp"

namespace standcal::store {

Status WriteTextFile(const std::string& path, const std::string& text) { return WriteFileAtomically(path, text); }

}  // namespace standcal::store
