#include "standcal/common/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <utility>

namespace standcal {

namespace fs = std::filesystem;

namespace {

// Writes are collected up to this size before a write(2): `standcal apply`
// streams one CSV row at a time.
constexpr std::size_t kBufferSize = 64 * 1024;

Error IoError(const fs::path& file, const std::string& step, int error_number) {
  return MakeError(Error::Code::kIo, file.string() + ": " + step + ": " + std::strerror(error_number));
}

}  // namespace

AtomicFile::AtomicFile(fs::path target, fs::path temp, int fd)
    : target_(std::move(target)), temp_(std::move(temp)), fd_(fd) {}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : target_(std::move(other.target_)),
      temp_(std::move(other.temp_)),
      fd_(std::exchange(other.fd_, -1)),
      buffer_(std::move(other.buffer_)) {}

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    Discard();
    target_ = std::move(other.target_);
    temp_ = std::move(other.temp_);
    fd_ = std::exchange(other.fd_, -1);
    buffer_ = std::move(other.buffer_);
  }
  return *this;
}

AtomicFile::~AtomicFile() { Discard(); }

void AtomicFile::Discard() {
  if (fd_ < 0) return;
  ::close(fd_);
  ::unlink(temp_.c_str());
  fd_ = -1;
}

Error AtomicFile::Abandon(const fs::path& file, const std::string& step, int error_number) {
  Error e = IoError(file, step, error_number);
  Discard();
  return e;
}

Result<AtomicFile> AtomicFile::Create(const fs::path& target) {
  // Unique per process and per call: concurrent writers never share one.
  static std::atomic<unsigned long> counter{0};
  fs::path temp = target;
  temp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) return IoError(temp, "cannot create", errno);
  return AtomicFile(target, std::move(temp), fd);
}

Status AtomicFile::WriteAll(std::string_view text) {
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    // write(2) returning 0 for a non-empty request is not an error it names;
    // ENOSPC is what it means on a regular file.
    if (n <= 0) return Abandon(temp_, "write", n < 0 ? errno : ENOSPC);
    done += static_cast<std::size_t>(n);
  }
  return OkStatus();
}

Status AtomicFile::Write(std::string_view text) {
  if (fd_ < 0) return IoError(temp_, "write", EBADF);
  if (buffer_.size() + text.size() < kBufferSize) {
    buffer_.append(text);
    return OkStatus();
  }
  if (Status s = WriteAll(buffer_); !s) return s;
  buffer_.clear();
  return WriteAll(text);
}

Status AtomicFile::Commit() {
  if (fd_ < 0) return IoError(temp_, "commit", EBADF);
  if (Status s = WriteAll(buffer_); !s) return s;
  buffer_.clear();
  if (::fsync(fd_) != 0) return Abandon(temp_, "fsync", errno);
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) {
    const int error_number = errno;
    ::unlink(temp_.c_str());
    return IoError(temp_, "close", error_number);
  }
  if (::rename(temp_.c_str(), target_.c_str()) != 0) {
    const int error_number = errno;
    ::unlink(temp_.c_str());
    return IoError(target_, "rename from " + temp_.filename().string(), error_number);
  }
  // The rename is durable only once the directory is: without this a power
  // loss can bring back the earlier file (or none) after a run reported the
  // new one written.
  fs::path dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0)
    return IoError(dir, "cannot open the directory to fsync it (" + target_.filename().string() + " is written)",
                   errno);
  // EINVAL: a file system without fsync on directories; nothing more to do.
  const int synced = ::fsync(dir_fd) == 0 || errno == EINVAL ? 0 : errno;
  ::close(dir_fd);
  if (synced != 0)
    return IoError(dir, "fsync of the directory (" + target_.filename().string() + " is written)", synced);
  return OkStatus();
}

Status WriteFileAtomically(const fs::path& target, std::string_view contents) {
  Result<AtomicFile> file = AtomicFile::Create(target);
  if (!file) return file.error();
  if (Status s = file->Write(contents); !s) return s;
  return file->Commit();
}

}  // namespace standcal
