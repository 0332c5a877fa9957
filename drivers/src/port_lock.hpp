#pragma once
// One process per serial port (docs/protocols.md §3, "One process per
// port"): a transport that opens a port takes it exclusively — flock() on the
// open device node, then TIOCEXCL — so a second process opening the same
// port is refused at once, with the holder's PID from /proc/locks.
//
// flock() rather than a UUCP lock file (/run/lock/LCK..ttyUSB0): it works on
// any device node, pseudo-terminals included (/dev/pts/N has no UUCP name,
// and a pty's master side is usually opened without any lock file); it
// belongs to the open file, so it goes when the process ends however it ends
// (no stale lock file, no PID reuse to guess at); it needs no writable lock
// directory; and a port reached by another name (a /dev/serial/by-id/
// symlink, the simulator's re-pointed link) is the same inode and the same
// lock. TIOCEXCL on top refuses even programs that take no lock (except
// with CAP_SYS_ADMIN, i.e. root), and is cleared again before closing: a
// pty whose other end stays open would keep the flag after we close it.
#include <string>

#include "standcal/common/result.hpp"

namespace standcal::drivers::detail {

// Takes the port just opened as `fd` from `path`. On failure (another open
// file holds the lock) an error naming the holder; `fd` is left to the
// caller to close.
Status LockPort(int fd, const std::string& path);
// Clears TIOCEXCL before the caller closes `fd` (the lock goes with the close).
void UnlockPort(int fd);
// The process holding `path`'s flock, e.g. "process 4242 (standcal run
// --config x.yaml)", from /proc/locks; "" when none (or /proc cannot tell).
std::string PortHolder(const std::string& path);
// open() said EBUSY: `path` was opened exclusively (TIOCEXCL) elsewhere.
Error PortBusyError(const std::string& path);

}  // namespace standcal::drivers::detail
