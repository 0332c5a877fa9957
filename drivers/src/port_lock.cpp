#include "port_lock.hpp"

#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace standcal::drivers::detail {

namespace {

// "standcal run --config x.yaml" from /proc/PID/cmdline (first words, bounded).
std::string CommandLine(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string words;
  size_t start = 0;
  for (int n = 0; start < raw.size() && n < 4; ++n) {
    size_t end = raw.find('\0', start);
    if (end == std::string::npos) end = raw.size();
    std::string w = raw.substr(start, end - start);
    if (n == 0) w = w.substr(w.rfind('/') == std::string::npos ? 0 : w.rfind('/') + 1);
    words += (words.empty() ? "" : " ") + w;
    start = end + 1;
  }
  if (words.size() > 120) words = words.substr(0, 117) + "...";
  return words;
}

std::string Refusal(const std::string& path, const std::string& holder) {
  return "serial port " + path + " is in use by " + (holder.empty() ? "another process" : holder) +
         ": one process per port (a second run or daemon on the same stand?); stop it, or use another port";
}

}  // namespace

std::string PortHolder(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    // "1: FLOCK  ADVISORY  WRITE 16901 00:1a:3 0 EOF"; blocked waiters have "->".
    std::istringstream f(line);
    std::string id, kind, mode, rw, dev;
    long pid = 0;
    if (!(f >> id >> kind)) continue;
    if (kind == "->" && !(f >> kind)) continue;
    if (kind != "FLOCK" || !(f >> mode >> rw >> pid >> dev)) continue;
    unsigned maj = 0, min = 0;
    unsigned long long ino = 0;
    if (std::sscanf(dev.c_str(), "%x:%x:%llu", &maj, &min, &ino) != 3) continue;
    if (maj != major(st.st_dev) || min != minor(st.st_dev) || ino != st.st_ino) continue;
    if (line.find("->") != std::string::npos) continue;  // a waiter, not the holder
    const std::string cmd = CommandLine(pid);
    return "process " + std::to_string(pid) + (cmd.empty() ? "" : " (" + cmd + ")");
  }
  return "";
}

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
