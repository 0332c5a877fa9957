#include "port_lock.hpp"

#include "standcal/common/file_lock.hpp"

#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace standcal::drivers::detail {

namespace {

std::string Refusal(const std::string& path, const std::string& holder) {
  return "serial port " + path + " is in use by " + (holder.empty() ? "another process" : holder) +
         ": one process per port (a second run or daemon on the same stand?); stop it, or use another port";
}

}  // namespace

std::string PortHolder(const std::string& path) { return FlockHolder(path); }

Status LockPort(int fd, const std::string& path) {
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) return MakeError(Error::Code::kInvalidArgument, Refusal(path, PortHolder(path)));
    return MakeError(Error::Code::kIo, "flock " + path + ": " + std::strerror(errno));
  }
  // Not fatal where the driver does not support it: the flock still holds.
  (void)::ioctl(fd, TIOCEXCL);
  return OkStatus();
}

void UnlockPort(int fd) { (void)::ioctl(fd, TIOCNXCL); }

Error PortBusyError(const std::string& path) {
  const std::string holder = PortHolder(path);
  if (!holder.empty()) return MakeError(Error::Code::kInvalidArgument, Refusal(path, holder));
  return MakeError(Error::Code::kInvalidArgument,
                   "serial port " + path +
                       " is busy: opened exclusively (TIOCEXCL) by a program that holds no lock on it, or left "
                       "so by a process that ended while the port's other end stayed open (a pseudo-terminal)");
}

}  // namespace standcal::drivers::detail
