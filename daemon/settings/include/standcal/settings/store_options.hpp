#pragma once
// `store:` — where runs are kept (standcal/store/run_store.hpp).
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::config {
class Section;
}

namespace standcal::settings {

// `store:` configuration.
struct RunStoreOptions {
  std::string data_dir = "/var/lib/standcal/runs";  // DIR; runs live in DIR/<run-id>/
  bool store_raw_samples = false;                   // keep every sample (≈ 30 B per sample)
  int busy_timeout_ms = 5000;                       // a reader (CLI report) may hold a lock briefly
  // Joint plans kept between runs (estimator/plan_cache.hpp); empty: DIR/plan-cache.
  std::string plan_cache_dir;
  [[nodiscard]] Status Validate() const;
  static RunStoreOptions FromYaml(const config::Section& store);  // throws ConfigError
};

}  // namespace standcal::settings
