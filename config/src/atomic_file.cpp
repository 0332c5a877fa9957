#include "standcal/config/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace standcal::config {

std::string WriteFileAtomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return tmp + ": cannot create: " + std::strerror(errno);
  std::string error;
  for (std::size_t done = 0; done < content.size() && error.empty();) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      error = tmp + ": write: " + std::strerror(errno);
    else
      done += static_cast<std::size_t>(n);
  }
  if (error.empty() && ::fsync(fd) != 0) error = tmp + ": fsync: " + std::strerror(errno);
  if (::close(fd) != 0 && error.empty()) error = tmp + ": close: " + std::strerror(errno);
  if (error.empty() && ::rename(tmp.c_str(), path.c_str()) != 0) error = path + ": rename: " + std::strerror(errno);
  if (!error.empty()) ::unlink(tmp.c_str());
  return error;
}

}  // namespace standcal::config
