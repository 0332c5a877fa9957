#pragma once
// The process exit codes of `standcal` (docs/daemon.md): 0 success, 1 the
// work failed, 2 bad command line or configuration. The CLI and the service
// (`standcal daemon --once`) share them.
namespace standcal::run {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;

}  // namespace standcal::run
