#include "standcal/settings/store_options.hpp"

#include "standcal/config/section.hpp"

namespace standcal::settings {

Status RunStoreOptions::Validate() const {
  if (data_dir.empty()) return InvalidArgument("store.data_dir must not be empty");
  if (busy_timeout_ms < 0) return InvalidArgument("store.busy_timeout_ms must be >= 0");
  return OkStatus();
}

RunStoreOptions RunStoreOptions::FromYaml(const config::Section& s) {
  s.RejectUnknownKeys({"data_dir", "store_raw_samples", "busy_timeout_ms", "plan_cache_dir"});
  RunStoreOptions o;
  o.data_dir = s.String("data_dir", o.data_dir);
  o.store_raw_samples = s.Boolean("store_raw_samples", o.store_raw_samples);
  o.busy_timeout_ms = static_cast<int>(s.Integer("busy_timeout_ms", o.busy_timeout_ms, 0, 600000));
  o.plan_cache_dir = s.String("plan_cache_dir", o.plan_cache_dir);
  if (Status v = o.Validate(); !v) s.Fail("", v.error().message);
  return o;
}

}  // namespace standcal::settings
