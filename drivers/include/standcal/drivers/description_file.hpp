#pragma once
// Device descriptions kept in their own YAML files (config/devices/): a
// config key names one by path, and the file says what it describes with a
// top-level `kind:`. Start-up only (throws config::ConfigError).
#include <string>

#include "standcal/config/section.hpp"

namespace standcal::drivers {

// Resolves `path` against the folder of the file `parent` came from (or the
// working directory when that is not a file), refuses anything that is not a
// regular file of at most 1 MiB, loads it and checks its `kind:` equals
// `kind`. Any failure, including a syntax error inside the file, is a
// ConfigError at (parent, key) whose text carries the file's own message.
config::Section LoadDescriptionFile(const config::Section& parent, const std::string& key, const std::string& path,
                                    const std::string& kind);

// Runs `load` on a description and reports any ConfigError it throws at
// (parent, key), with the description's own file, key and message inside, so
// the error names both the config key that chose the description and the
// place in the description that is wrong.
template <typename F>
auto AtDescriptionKey(const config::Section& parent, const std::string& key, F&& load) -> decltype(load()) {
  try {
    return load();
  } catch (const config::ConfigError& e) {
    parent.Fail(key, std::string("in the description: ") + e.what());
  }
}

}  // namespace standcal::drivers
