#include "standcal/drivers/tcp_transport.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "serial_common.hpp"

namespace standcal::drivers {

TcpTransport::TcpTransport(std::string host, int port, std::chrono::milliseconds connect_timeout)
    : host_(std::move(host)), port_(port), connect_timeout_(connect_timeout) {}

TcpTransport::~TcpTransport() { Close(); }

void TcpTransport::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status TcpTransport::Open() {
  Close();
  if (host_.empty() || port_ < 1 || port_ > 65535)
    return MakeError(Error::Code::kInvalidArgument, "tcp: need a host and a port 1..65535");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int gai = ::getaddrinfo(host_.c_str(), std::to_string(port_).c_str(), &hints, &res);
  if (gai != 0) return MakeError(Error::Code::kNotConnected, Describe() + ": cannot resolve: " + ::gai_strerror(gai));
  std::string last = "no address";
  Error::Code code = Error::Code::kNotConnected;
  for (addrinfo* a = res; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last = std::strerror(errno);
      continue;
    }
    int rc = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      rc = ::poll(&p, 1, static_cast<int>(connect_timeout_.count()));
      if (rc == 0) {
        ::close(fd);
        last = "no connection within " + std::to_string(connect_timeout_.count()) + " ms";
        code = Error::Code::kTimeout;
        continue;
      }
      int err = 0;
      socklen_t len = sizeof err;
      ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
      rc = err == 0 ? 0 : -1;
      errno = err;
    }
    if (rc != 0) {
      last = std::strerror(errno);
      ::close(fd);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // short commands: no Nagle delay
    fd_ = fd;
    break;
  }
  ::freeaddrinfo(res);
  if (fd_ < 0) return MakeError(code, Describe() + ": cannot connect: " + last);
  return OkStatus();
}

Result<size_t> TcpTransport::Read(uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (fd_ < 0) return MakeError(Error::Code::kNotConnected, Describe() + " is not connected");
  auto r = detail::PollRead(fd_, buf, size, timeout, Describe());
  if (!r.ok()) Close();
  return r;
}

Status TcpTransport::Write(const uint8_t* buf, size_t size, std::chrono::milliseconds timeout) {
  if (fd_ < 0) return MakeError(Error::Code::kNotConnected, Describe() + " is not connected");
  auto r = detail::PollWrite(fd_, buf, size, timeout, Describe(), /*socket=*/true);
  if (!r.ok() && r.error().code == Error::Code::kIo) Close();
  return r;
}

Status TcpTransport::Flush() {
  if (fd_ < 0) return MakeError(Error::Code::kNotConnected, Describe() + " is not connected");
  uint8_t sink[512];
  while (true) {
    const ssize_t n = ::recv(fd_, sink, sizeof sink, MSG_DONTWAIT);
    if (n > 0) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return OkStatus();
    if (n < 0 && errno == EINTR) continue;
    Close();
    return MakeError(Error::Code::kIo, Describe() + ": connection closed by the peer");
  }
}

}  // namespace standcal::drivers
