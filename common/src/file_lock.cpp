#include "standcal/common/file_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

namespace standcal {

std::string ProcessCommandLine(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string words;
  size_t start = 0;
  for (int n = 0; start < raw.size() && n < 4; ++n) {
    size_t end = raw.find('\0', start);
    if (end == std::string::npos) end = raw.size();
    std::string w = raw.substr(start, end - start);
    if (n == 0 && w.rfind('/') != std::string::npos) w = w.substr(w.rfind('/') + 1);
    words += (words.empty() ? "" : " ") + w;
    start = end + 1;
  }
  if (words.size() > 120) words = words.substr(0, 117) + "...";
  return words;
}

std::string FlockHolder(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  std::ifstream locks("/proc/locks");
  std::string line;
  while (std::getline(locks, line)) {
    // "1: FLOCK  ADVISORY  WRITE 16901 00:1a:3 0 EOF"; a blocked waiter's line has "->".
    if (line.find("->") != std::string::npos) continue;
    std::istringstream f(line);
    std::string id, kind, mode, rw, dev;
    long pid = 0;
    if (!(f >> id >> kind) || kind != "FLOCK" || !(f >> mode >> rw >> pid >> dev)) continue;
    unsigned maj = 0, min = 0;
    unsigned long long ino = 0;
    if (std::sscanf(dev.c_str(), "%x:%x:%llu", &maj, &min, &ino) != 3) continue;
    if (maj != major(st.st_dev) || min != minor(st.st_dev) || ino != st.st_ino) continue;
    const std::string cmd = ProcessCommandLine(pid);
    return "process " + std::to_string(pid) + (cmd.empty() ? "" : " (" + cmd + ")");
  }
  return "";
}

namespace {

// What the holder wrote: "process PID (command), about" from its lines
// "pid", "command", "about"; "" when it has not written yet.
std::string WrittenHolder(int fd) {
  std::string text;
  char buf[1024];
  ssize_t n = 0;
  off_t at = 0;
  while ((n = ::pread(fd, buf, sizeof buf, at)) > 0 && text.size() < 4096) {
    text.append(buf, size_t(n));
    at += n;
  }
  std::istringstream in(text);
  std::string pid, cmd, about;
  if (!std::getline(in, pid) || pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) return "";
  std::getline(in, cmd);
  std::getline(in, about);
  return "process " + pid + (cmd.empty() ? "" : " (" + cmd + ")") + (about.empty() ? "" : ", " + about);
}

}  // namespace

Result<FileLock> FileLock::Take(const std::string& path, const std::string& what, const std::string& about) {
  int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  // A lock that exists in a directory this process cannot write (mounted
  // read-only, another owner): flock(2) works on a file opened for reading
  // as well; only the holder's words cannot be written then.
  if (fd < 0 && (errno == EROFS || errno == EACCES)) fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return MakeError(Error::Code::kIo, "cannot open the lock " + path + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    std::string holder;
    if (err == EWOULDBLOCK) {
      // The holder's own words when they are its (a holder killed earlier may
      // have left its words behind for the moment before the new one writes).
      holder = FlockHolder(path);
      const std::string written = WrittenHolder(fd);
      const auto pid_of = [](const std::string& h) { return h.substr(0, h.find_first_of(" ,", 8)); };
      if (!written.empty() && (holder.empty() || pid_of(holder) == pid_of(written))) holder = written;
    }
    ::close(fd);
    if (err != EWOULDBLOCK) return MakeError(Error::Code::kIo, "cannot lock " + path + ": " + std::strerror(err));
    return MakeError(Error::Code::kBusy, what + " is in use by " + (holder.empty() ? "another process" : holder) +
                                             " (lock " + path +
                                             "): one process per stand and data directory; "
                                             "stop that one, or wait for it to end");
  }
  // Who holds it, for the process a later attempt is refused by. Not fatal
  // when it cannot be written (a full disk): the lock holds all the same.
  const long pid = long(::getpid());
  const std::string text = std::to_string(pid) + "\n" + ProcessCommandLine(pid) + "\n" + about + "\n";
  if (::ftruncate(fd, 0) == 0) (void)!::pwrite(fd, text.data(), text.size(), 0);
  return FileLock(fd, path);
}

FileLock::FileLock(FileLock&& other) noexcept : fd_(other.fd_), path_(std::move(other.path_)) { other.fd_ = -1; }

FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    path_ = std::move(other.path_);
    other.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() {
  if (fd_ < 0) return;
  // Emptied first, so a reader never names a holder that has gone.
  (void)!::ftruncate(fd_, 0);
  ::close(fd_);
}

}  // namespace standcal
