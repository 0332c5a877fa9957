#include "standcal/sim/pty.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

namespace standcal::sim {

namespace {
speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      return B115200;
  }
}
}  // namespace

Pty::~Pty() { Close(); }

std::string Pty::Open(int baud) {
  Close();
  char name[256] = {0};
  if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0)
    return std::string("openpty failed: ") + std::strerror(errno);
  slave_path_ = name;
  termios t{};
  if (tcgetattr(slave_, &t) != 0) return std::string("tcgetattr on pty failed: ") + std::strerror(errno);
  cfmakeraw(&t);
  cfsetispeed(&t, BaudConstant(baud));
  cfsetospeed(&t, BaudConstant(baud));
  t.c_cflag |= CLOCAL | CREAD;
  if (tcsetattr(slave_, TCSANOW, &t) != 0) return std::string("tcsetattr on pty failed: ") + std::strerror(errno);
  const int fl = fcntl(master_, F_GETFL);
  fcntl(master_, F_SETFL, fl | O_NONBLOCK);
  fcntl(master_, F_SETFD, FD_CLOEXEC);
  fcntl(slave_, F_SETFD, FD_CLOEXEC);
  return "";
}

void Pty::Close() {
  if (master_ >= 0) close(master_);
  if (slave_ >= 0) close(slave_);
  master_ = slave_ = -1;
}

size_t Pty::WriteSome(const uint8_t* data, size_t size) {
  size_t done = 0;
  while (done < size) {
    const ssize_t n = write(master_, data + done, size - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;  // EAGAIN (buffer full) or error: the rest is lost
  }
  return done;
}

size_t Pty::SlaveQueued() const {
  int n = 0;
  if (slave_ < 0 || ioctl(slave_, TIOCINQ, &n) != 0 || n < 0) return 0;
  return static_cast<size_t>(n);
}

PtyRelay::PtyRelay(Pty& server, Pty& client, double gap_s, std::function<bool()> corrupt_next)
    : server_(server), client_(client), gap_s_(gap_s), corrupt_next_(std::move(corrupt_next)) {}

PtyRelay::~PtyRelay() { Stop(); }

void PtyRelay::Start() {
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void PtyRelay::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void PtyRelay::Run() {
  std::vector<uint8_t> frame;
  uint8_t buf[4096];
  const int gap_ms = std::max(1, static_cast<int>(gap_s_ * 1000.0 + 0.999));
  while (!stop_) {
    pollfd fds[2] = {{server_.master(), POLLIN, 0}, {client_.master(), POLLIN, 0}};
    const int rc = poll(fds, 2, frame.empty() ? 100 : gap_ms);
    if (rc < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (rc == 0) {
      if (!frame.empty()) {
        if (corrupt_next_ && corrupt_next_()) frame.back() ^= 0xFF;
        client_.WriteSome(frame.data(), frame.size());
        frame.clear();
        ++frames_to_client_;
      }
      continue;
    }
    if (fds[0].revents & POLLIN) {
      const ssize_t n = read(server_.master(), buf, sizeof buf);
      if (n > 0) frame.insert(frame.end(), buf, buf + n);
    }
    if (fds[1].revents & POLLIN) {
      const ssize_t n = read(client_.master(), buf, sizeof buf);
      if (n > 0) server_.WriteSome(buf, static_cast<size_t>(n));
    }
    if ((fds[0].revents | fds[1].revents) & (POLLHUP | POLLERR)) {
      // Cannot happen while we hold the slaves open; avoid a busy loop anyway.
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
}

}  // namespace standcal::sim
