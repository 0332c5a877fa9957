#pragma once
// One process per resource (docs/daemon.md §9, "One process per stand"): an
// exclusive advisory lock on a file, held for the life of a FileLock.
//
// flock(2) rather than a PID file checked by hand: the lock belongs to the
// open file, so it goes when the process ends however it ends (SIGKILL, a
// crash, power loss) — no stale lock to clean up and no PID reuse to guess at.
// The holder writes who it is into the file (PID, command line, what it
// drives), so the process refused can say who holds it; /proc/locks names the
// PID as well when the file has not been written yet.
#include <string>

#include "standcal/common/result.hpp"

namespace standcal {

class FileLock {
 public:
  // Opens (creating, mode 0644) `path` and takes it exclusively without
  // waiting. `what` names the resource for messages ("data directory
  // /var/lib/standcal"); `about` is written into the file after the PID and
  // command line (e.g. "stand: modbus-tcp 10.0.0.7:502"), for the process a
  // later attempt is refused by. Held elsewhere: kBusy, the message naming
  // `what` and the holder ("process 4242 (standcal run --config x.yaml),
  // stand: …"). A lock that exists but cannot be written (a read-only
  // directory) is taken read-only. Other failures (no lock file, and none can
  // be made): kIo with the path and the system's reason.
  static Result<FileLock> Take(const std::string& path, const std::string& what, const std::string& about = "");

  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();  // releases the lock (the file stays: removing it would race a new holder)

  const std::string& path() const { return path_; }

 private:
  FileLock(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::string path_;
};

// The process holding a flock on `fd`'s file (the open file of `path`), e.g.
// "process 4242 (standcal run --config x.yaml)", from /proc/locks; "" when
// none is held or /proc cannot tell.
std::string FlockHolder(const std::string& path);

// "standcal run --config x.yaml": the first words of process `pid`'s command
// line (its program's base name first), at most 120 characters; "" if gone.
std::string ProcessCommandLine(long pid);

}  // namespace standcal
