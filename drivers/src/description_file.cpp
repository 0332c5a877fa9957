#include "standcal/drivers/description_file.hpp"

#include <sys/stat.h>

#include <filesystem>

namespace standcal::drivers {

config::Section LoadDescriptionFile(const config::Section& parent, const std::string& key, const std::string& path,
                                    const std::string& kind) {
  namespace fs = std::filesystem;
  if (path.empty()) parent.Fail(key, "expected a description: a file path or a mapping");
  fs::path p(path);
  if (p.is_relative()) {
    std::error_code ec;
    const fs::path cfg(parent.file());
    if (cfg.has_parent_path() && fs::is_regular_file(cfg, ec)) p = cfg.parent_path() / p;
  }
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0)
    parent.Fail(key, "the description file " + p.string() + " does not exist (a relative path is taken from " +
                         "the folder of " + parent.file() + ")");
  if (!S_ISREG(st.st_mode)) parent.Fail(key, p.string() + " is not a regular file");
  if (st.st_size > (1 << 20)) parent.Fail(key, p.string() + " is larger than 1 MiB: not a device description");
  return AtDescriptionKey(parent, key, [&] {
    config::Section s = config::Section::LoadFile(p.string());
    const std::string k = s.String("kind", "");
    if (k != kind)
      s.Fail("kind", "this key says what the file describes; expected '" + kind + "' here, got '" + k + "'");
    return s;
  });
}

}  // namespace standcal::drivers
