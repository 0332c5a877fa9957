#include "standcal/sim/command_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include <spdlog/spdlog.h>

#include "standcal/sim/stand.hpp"

namespace standcal::sim {

namespace {
constexpr size_t kMaxRequest = 4096;
}  // namespace

CommandServer::~CommandServer() { Stop(); }

std::string CommandServer::EndpointLine() const {
  if (o_.transport == CommandServerOptions::Transport::kPty) return "command-serial " + pty_.slave_path();
  return "command-tcp 127.0.0.1:" + std::to_string(bound_port_);
}

CommandServerStats CommandServer::Stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

bool CommandServer::OpenListener() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return false;
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(bound_port_ ? bound_port_ : o_.port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 8) != 0) {
    ::close(fd);
    return false;
  }
  socklen_t al = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &al);
  bound_port_ = ntohs(a.sin_port);
  listen_fd_ = fd;
  return true;
}

std::string CommandServer::Start() {
  if (Status s = o_.Validate(); !s) return s.error().message;
  if (o_.transport == CommandServerOptions::Transport::kPty) {
    if (auto e = pty_.Open(115200); !e.empty()) return "command pty: " + e;
    clients_.push_back({pty_.master(), "", std::nullopt});
  } else if (!OpenListener()) {
    return "cannot listen on 127.0.0.1:" + std::to_string(o_.port) + " for the command set: " + std::strerror(errno);
  }
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
  return "";
}

void CommandServer::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (o_.transport == CommandServerOptions::Transport::kTcp)
    for (const Client& c : clients_) ::close(c.fd);
  clients_.clear();
  if (listen_fd_ >= 0) ::close(listen_fd_);
  listen_fd_ = -1;
  pty_.Close();
}

void CommandServer::Send(Client& c, const Answer& a) {
  if (a.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(a.delay_ms));
  const auto* p = reinterpret_cast<const uint8_t*>(a.bytes.data());
  if (o_.transport == CommandServerOptions::Transport::kPty)
    (void)pty_.WriteSome(p, a.bytes.size());
  else
    (void)::send(c.fd, p, a.bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

void CommandServer::ServeBytes(Client& c) {
  const std::string& term = o_.set.send_terminator;
  // A controller works through its input in order: nothing after an
  // operation-complete query is read before its reply went out.
  while (!c.held) {
    std::string line;
    bool raw = false;
    for (const std::string& r : raw_commands_)
      if (c.in.compare(0, r.size(), r) == 0) {
        line = r;
        c.in.erase(0, r.size());
        raw = true;
        break;
      }
    if (!raw) {
      const size_t at = c.in.find(term);
      if (at == std::string::npos) break;
      line = c.in.substr(0, at);
      c.in.erase(0, at + term.size());
    }
    const Answer a = Handle(line);
    if (!a.reply) continue;
    if (a.after_motion && !AtRest()) {
      c.held = a;
      std::lock_guard lock(stats_mutex_);
      ++stats_.held_replies;
      break;
    }
    Send(c, a);
  }
  if (c.in.size() > kMaxRequest) c.in.clear();  // no terminator in sight: noise
}

void CommandServer::Run() {
  const bool tcp = o_.transport == CommandServerOptions::Transport::kTcp;
  while (!stop_) {
    if (tcp) {
      bool pending = false;
      if (port_.RefuseConnections(&pending) || pending) {
        for (const Client& c : clients_) ::close(c.fd);
        clients_.clear();
        if (listen_fd_ >= 0) ::close(listen_fd_);
        listen_fd_ = -1;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      if (listen_fd_ < 0 && !OpenListener()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
    }
    // Operation-complete replies go out once the axes stopped.
    for (Client& c : clients_)
      if (c.held && AtRest()) {
        const Answer a = *c.held;
        c.held.reset();
        Send(c, a);
        ServeBytes(c);
      }
    std::vector<pollfd> fds;
    if (tcp) fds.push_back({listen_fd_, POLLIN, 0});
    for (const Client& c : clients_) fds.push_back({c.fd, POLLIN, 0});
    if (::poll(fds.data(), fds.size(), 20) <= 0) continue;
    size_t first = 0;
    if (tcp) {
      first = 1;
      if (fds[0].revents & POLLIN) {
        const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
        if (fd >= 0) {
          clients_.push_back({fd, "", std::nullopt});
          std::lock_guard lock(stats_mutex_);
          ++stats_.connections;
        }
      }
    }
    std::vector<int> closed;
    for (size_t i = first; i < fds.size(); ++i) {
      if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      Client* c = nullptr;
      for (Client& x : clients_)
        if (x.fd == fds[i].fd) c = &x;
      if (!c) continue;
      char buf[1024];
      const ssize_t n = ::read(c->fd, buf, sizeof buf);
      if (n > 0) {
        c->in.append(buf, static_cast<size_t>(n));
        ServeBytes(*c);
      } else if (tcp && (n == 0 || (errno != EAGAIN && errno != EINTR))) {
        closed.push_back(c->fd);
      } else if (!tcp && n <= 0) {
        // The pty's slave side has no reader (the driver closed it): wait.
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    for (int fd : closed) {
      ::close(fd);
      for (size_t k = 0; k < clients_.size(); ++k)
        if (clients_[k].fd == fd) {
          clients_.erase(clients_.begin() + static_cast<long>(k));
          break;
        }
    }
  }
}

}  // namespace standcal::sim
