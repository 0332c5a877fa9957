#include "standcal/store/atomic_text_file.hpp"

#include <filesystem>
#include <fstream>

namespace standcal::store {

Status WriteTextFile(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) return MakeError(Error::Code::kIo, "cannot write " + tmp + " (disk full or read-only?)");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return MakeError(Error::Code::kIo, "cannot rename " + tmp + ": " + ec.message());
  return OkStatus();
}

}  // namespace standcal::store
