#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "port_lock.hpp"
#include "serial_common.hpp"
#include "standcal/drivers/serial_transport.hpp"

namespace standcal::drivers {

namespace {
bool BaudToSpeed(int baud, speed_t& out) {
  switch (baud) {
#define B_(n)   \
  case n:       \
    out = B##n; \
    return true;
    B_(1200)
    B_(2400)
    B_(4800)
    B_(9600)
    B_(19200) B_(38400) B_(57600) B_(115200) B_(230400) B_(460800) B_(500000) B_(576000) B_(921600) B_(1000000)
        B_(1500000) B_(2000000)
#undef B_
            default : return false;
  }
}
std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }
}  // namespace

Status SerialSettings::Validate() const {
  if (device.empty()) return InvalidArgument("serial device is empty");
  speed_t s;
  if (!BaudToSpeed(baud, s))
    return InvalidArgument("baud " + std::to_string(baud) +
                           " is not supported; allowed: 1200 2400 4800 9600 19200 38400 57600 115200 230400 460800 "
                           "500000 576000 921600 1000000 1500000 2000000");
  if (parity != 'N' && parity != 'E' && parity != 'O') return InvalidArgument("parity must be N, E or O");
  if (data_bits < 5 || data_bits > 8) return InvalidArgument("data_bits must be 5..8");
  if (stop_bits != 1 && stop_bits != 2) return InvalidArgument("stop_bits must be 1 or 2");
  return OkStatus();
}

std::string SerialSettings::Framing() const {
  return std::to_string(baud) + " " + std::to_string(data_bits) + parity + std::to_string(stop_bits);
}

TermiosTransport::TermiosTransport(SerialSettings settings) : settings_(std::move(settings)) {}
TermiosTransport::~TermiosTransport() { Close(); }

std::string TermiosTransport::Describe() const {
  std::string s = "serial " + settings_.device;
  if (fd_ >= 0 && opened_path_ != settings_.device) s += " (" + opened_path_ + ")";
  return s + " " + settings_.Framing() + " (termios)";
}

Status TermiosTransport::Open() {
  Close();
  if (Status v = settings_.Validate(); !v) return v.error();
  std::string dev = settings_.device;
  if (IsUsbSpec(dev)) {  // resolve by USB identity on every Open (survives renumbering)
    auto m = ParseUsbMatch(dev);
    if (!m.ok()) return m.error();
    auto found = FindUsbPort(*m);
    if (!found.ok()) return found.error();
    dev = *found;
  }
  int fd = ::open(dev.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (errno == EBUSY) return detail::PortBusyError(dev);
    return MakeError(Error::Code::kNotConnected, Errno("cannot open " + dev));
  }
  if (!::isatty(fd)) {
    ::close(fd);
    return MakeError(Error::Code::kInvalidArgument, dev + " is not a terminal device");
  }
  if (Status locked = detail::LockPort(fd, dev); !locked.ok()) {
    ::close(fd);
    return locked;
  }
  termios t{};
  if (::tcgetattr(fd, &t) != 0) {
    auto e = MakeError(Error::Code::kIo, Errno("tcgetattr " + dev));
    detail::UnlockPort(fd);
    ::close(fd);
    return e;
  }
  ::cfmakeraw(&t);
  speed_t speed{};
  BaudToSpeed(settings_.baud, speed);
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  t.c_cflag &= ~(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
  t.c_cflag |= CLOCAL | CREAD;
  switch (settings_.data_bits) {
    case 5:
      t.c_cflag |= CS5;
      break;
    case 6:
      t.c_cflag |= CS6;
      break;
    case 7:
      t.c_cflag |= CS7;
      break;
    default:
      t.c_cflag |= CS8;
      break;
  }
  if (settings_.parity == 'E') t.c_cflag |= PARENB;
  if (settings_.parity == 'O') t.c_cflag |= PARENB | PARODD;
  if (settings_.stop_bits == 2) t.c_cflag |= CSTOPB;
  t.c_iflag &= ~(IXON | IXOFF | IXANY);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (::tcsetattr(fd, TCSANOW, &t) != 0) {
    auto e = MakeError(Error::Code::kIo, Errno("tcsetattr " + dev + " " + settings_.Framing()));
    detail::UnlockPort(fd);
    ::close(fd);
    return e;
  }
  ::tcflush(fd, TCIFLUSH);
  fd_ = fd;
  opened_path_ = dev;
  return OkStatus();
}

void TermiosTransport::Close() {
  if (fd_ >= 0) {
    detail::UnlockPort(fd_);
    ::close(fd_);
  }
  fd_ = -1;
}

Result<size_t> TermiosTransport::Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (fd_ < 0) return MakeError(Error::Code::kNotConnected, settings_.device + " is not open");
  auto r = detail::PollRead(fd_, buf, size, timeout, opened_path_);
  if (!r.ok()) Close();
  return r;
}

Status TermiosTransport::Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (fd_ < 0) return MakeError(Error::Code::kNotConnected, settings_.device + " is not open");
  auto r = detail::PollWrite(fd_, buf, size, timeout, opened_path_);
  if (!r.ok() && r.error().code == Error::Code::kIo) Close();
  return r;
}

Status TermiosTransport::Flush() {
  if (fd_ < 0) return MakeError(Error::Code::kNotConnected, settings_.device + " is not open");
  if (::tcflush(fd_, TCIFLUSH) != 0) return MakeError(Error::Code::kIo, Errno("tcflush " + settings_.device));
  return OkStatus();
}

namespace detail {

Result<size_t> PollRead(int fd, uint8_t* buf, size_t size, std::chrono::milliseconds timeout, const std::string& name) {
  pollfd p{fd, POLLIN, 0};
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    int rc = ::poll(&p, 1, static_cast<int>(std::max<long>(0, left.count())));
    if (rc < 0) {
      if (errno == EINTR) continue;
      return MakeError(Error::Code::kIo, Errno("poll " + name));
    }
    if (rc == 0) return size_t{0};
    if (p.revents & POLLNVAL) return MakeError(Error::Code::kIo, name + ": descriptor no longer valid");
    // Read even on POLLHUP: bytes that arrived before the hang-up are still delivered.
    ssize_t n = ::read(fd, buf, size);
    if (n > 0) return static_cast<size_t>(n);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      if (p.revents & (POLLHUP | POLLERR))
        return MakeError(Error::Code::kIo, name + ": port hung up (device gone or other end closed)");
      continue;
    }
    if (n < 0) return MakeError(Error::Code::kIo, Errno("read " + name + " (device gone?)"));
    return MakeError(Error::Code::kIo, name + ": end of file (device gone or other end closed)");
  }
}

Status PollWrite(int fd, const uint8_t* buf, size_t size, std::chrono::milliseconds timeout, const std::string& name,
                 bool socket) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  size_t done = 0;
  while (done < size) {
    ssize_t n = socket ? ::send(fd, buf + done, size - done, MSG_NOSIGNAL) : ::write(fd, buf + done, size - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return MakeError(Error::Code::kIo, Errno("write " + name));
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      return MakeError(Error::Code::kTimeout,
                       "write " + name + ": line did not accept " + std::to_string(size - done) + " bytes in time");
    pollfd p{fd, POLLOUT, 0};
    int rc = ::poll(&p, 1, static_cast<int>(left.count()));
    if (rc < 0 && errno != EINTR) return MakeError(Error::Code::kIo, Errno("poll " + name));
    if (rc > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)))
      return MakeError(Error::Code::kIo, name + ": port hung up while writing");
  }
  return OkStatus();
}

}  // namespace detail
}  // namespace standcal::drivers
