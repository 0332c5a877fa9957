#include "standcal/control/control_socket.hpp"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <pwd.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace standcal::control {

namespace {

using Clock = std::chrono::steady_clock;

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

Result<sockaddr_un> MakeAddress(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path))
    return MakeError(Error::Code::kInvalidArgument, "control socket path '" + path + "' is empty or longer than " +
                                                        std::to_string(sizeof(addr.sun_path) - 1) + " bytes");
  std::memcpy(addr.sun_path, path.data(), path.size());
  return addr;
}

Result<gid_t> LookupGroup(const std::string& name) {
  long size = sysconf(_SC_GETGR_R_SIZE_MAX);
  std::vector<char> buf(size > 0 ? static_cast<std::size_t>(size) : 16384);
  group grp{};
  group* found = nullptr;
  int rc;
  while ((rc = getgrnam_r(name.c_str(), &grp, buf.data(), buf.size(), &found)) == ERANGE) buf.resize(buf.size() * 2);
  if (rc != 0) return MakeError(Error::Code::kIo, "getgrnam(" + name + "): " + std::strerror(rc));
  if (!found)
    return MakeError(Error::Code::kInvalidArgument,
                     "control.group '" + name + "' does not exist (see systemd/standcal.sysusers)");
  return grp.gr_gid;
}

Result<PeerCredentials> ReadPeerCredentials(int fd) {
  PeerCredentials peer;
  ucred cred{};
  socklen_t len = sizeof cred;
  if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0)
    return MakeError(Error::Code::kIo, Errno("SO_PEERCRED"));
  peer.pid = cred.pid;
  peer.uid = cred.uid;
  peer.gid = cred.gid;
#ifdef SO_PEERGROUPS
  // The peer's supplementary groups as they were at connect() — better than
  // looking the user up, which misses groups gained or dropped since login.
  std::vector<gid_t> groups(64);
  for (int tries = 0; tries < 4; ++tries) {
    socklen_t glen = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
    if (getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &glen) == 0) {
      groups.resize(glen / sizeof(gid_t));
      peer.groups = std::move(groups);
      break;
    }
    if (errno != ERANGE) break;
    groups.resize(glen / sizeof(gid_t) + 16);
  }
#endif
  return peer;
}

}  // namespace

bool GroupExists(const std::string& name) { return LookupGroup(name).ok(); }

StatusSnapshot StatusBoard::Get() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}
void StatusBoard::Set(StatusSnapshot snapshot) {
  std::lock_guard lock(mutex_);
  snapshot_ = std::move(snapshot);
}
void StatusBoard::Update(const std::function<void(StatusSnapshot&)>& change) {
  std::lock_guard lock(mutex_);
  change(snapshot_);
}

bool CommandQueue::Push(ControlCommand command) {
  {
    std::lock_guard lock(mutex_);
    if (queue_.size() >= capacity_) return false;
    if (command.kind == ControlCommandKind::kAbort && !abort_requested_.load()) {
      abort_reason_ = command.reason;
      abort_requested_.store(true);
    }
    queue_.push_back(std::move(command));
  }
  ready_.notify_one();
  return true;
}
std::string CommandQueue::abort_reason() const {
  std::lock_guard lock(mutex_);
  return abort_reason_;
}
std::optional<ControlCommand> CommandQueue::TryPop() {
  std::lock_guard lock(mutex_);
  if (queue_.empty()) return std::nullopt;
  ControlCommand c = std::move(queue_.front());
  queue_.pop_front();
  return c;
}
std::optional<ControlCommand> CommandQueue::WaitPop(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  if (!ready_.wait_for(lock, timeout, [&] { return !queue_.empty(); })) return std::nullopt;
  ControlCommand c = std::move(queue_.front());
  queue_.pop_front();
  return c;
}
std::size_t CommandQueue::size() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

bool IsPeerAuthorised(const PeerCredentials& peer, uid_t daemon_uid, std::optional<gid_t> group) {
  if (peer.uid == 0 || peer.uid == daemon_uid) return true;
  if (!group) return false;
  if (peer.gid == *group) return true;
  return std::find(peer.groups.begin(), peer.groups.end(), *group) != peer.groups.end();
}

std::string HandleControlLine(std::string_view line, const StatusSnapshot& status, CommandQueue& commands,
                              const PeerCredentials& peer, std::size_t max_request_bytes,
                              ControlRequestHandler* handler) {
  Result<ControlRequest> req = ParseControlRequest(line, max_request_bytes);
  if (!req) return FormatErrorReply(req.error().message);
  if (handler)
    if (std::optional<std::string> reply = handler->Handle(*req, peer)) return *reply;
  if (IsQueueCommand(req->kind))
    return FormatErrorReply(std::string(ToString(req->kind)) +
                            ": no run queue here (a foreground `standcal run`); the queue is `standcal daemon`'s");
  if (req->kind == ControlCommandKind::kStatus) return FormatStatusReply(status);
  ControlCommand cmd;
  cmd.kind = req->kind;
  cmd.reason = req->reason;
  cmd.peer_uid = peer.uid;
  cmd.peer_pid = peer.pid;
  cmd.received = Clock::now();
  if (!commands.Push(std::move(cmd))) return FormatErrorReply("busy: too many commands waiting for the run loop");
  return FormatQueuedReply(req->kind, status);
}

ControlServer::ControlServer(settings::ControlSocketOptions options, StatusBoard& status, CommandQueue& commands,
                             ControlRequestHandler* handler)
    : options_(std::move(options)), status_(status), commands_(commands), handler_(handler) {}

ControlServer::~ControlServer() { Stop(); }

ControlServer::Stats ControlServer::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

Status ControlServer::Start() {
  if (running()) return MakeError(Error::Code::kInvalidArgument, "control server already running");
  if (Status s = options_.Validate(); !s) return s.error();
  group_gid_.reset();
  if (!options_.group.empty()) {
    Result<gid_t> gid = LookupGroup(options_.group);
    if (!gid) return gid.error();
    group_gid_ = *gid;
  }
  Result<sockaddr_un> addr = MakeAddress(options_.socket_path);
  if (!addr) return addr.error();
  const std::string& path = options_.socket_path;

  // A socket file left by a crashed daemon is removed, but only if it is a
  // socket and nobody answers on it: never delete another file or steal the
  // socket of a daemon that is still running.
  struct stat st {};
  if (lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode))
      return MakeError(Error::Code::kInvalidArgument, path + " exists and is not a socket; not removing it");
    int probe = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (probe < 0) return MakeError(Error::Code::kIo, Errno("socket"));
    const bool answered = connect(probe, reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) == 0;
    close(probe);
    if (answered)
      return MakeError(Error::Code::kInvalidArgument,
                       path + ": another process is listening (is a daemon already running?)");
    if (unlink(path.c_str()) != 0 && errno != ENOENT)
      return MakeError(Error::Code::kIo, Errno("remove stale socket " + path));
  }

  int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return MakeError(Error::Code::kIo, Errno("socket"));
  // The file's mode between bind and chmod follows the umask; the runtime
  // directory (0750, RuntimeDirectoryMode) keeps others out during that window.
  if (bind(fd, reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) != 0) {
    Error e = MakeError(Error::Code::kIo, Errno("bind " + path));
    close(fd);
    return e;
  }
  if (chmod(path.c_str(), 0660) != 0 || (group_gid_ && chown(path.c_str(), static_cast<uid_t>(-1), *group_gid_) != 0)) {
    Error e = MakeError(Error::Code::kIo, Errno("set mode 0660 / group " + options_.group + " on " + path));
    close(fd);
    unlink(path.c_str());
    return e;
  }
  if (listen(fd, 16) != 0) {
    Error e = MakeError(Error::Code::kIo, Errno("listen " + path));
    close(fd);
    unlink(path.c_str());
    return e;
  }
  wake_fd_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake_fd_ < 0) {
    Error e = MakeError(Error::Code::kIo, Errno("eventfd"));
    close(fd);
    unlink(path.c_str());
    return e;
  }
  listen_fd_ = fd;
  thread_ = std::thread([this] { Loop(); });
  return OkStatus();
}

void ControlServer::Stop() {
  if (!thread_.joinable()) return;
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t n = write(wake_fd_, &one, sizeof one);
  thread_.join();
  close(listen_fd_);
  close(wake_fd_);
  listen_fd_ = wake_fd_ = -1;
  unlink(options_.socket_path.c_str());
}

namespace {
struct Client {
  int fd = -1;
  PeerCredentials peer;
  std::string in;
  std::string out;
  bool close_after_flush = false;
  Clock::time_point last_activity;
};
}  // namespace

void ControlServer::Loop() {
  std::vector<Client> clients;
  const uid_t daemon_uid = geteuid();
  const auto idle = std::chrono::milliseconds(options_.client_idle_timeout_ms);
  const std::size_t max_line = static_cast<std::size_t>(options_.max_request_bytes);
  auto bump = [&](uint64_t Stats::*field) {
    std::lock_guard lock(stats_mutex_);
    ++(stats_.*field);
  };

  for (;;) {
    std::vector<pollfd> fds;
    fds.push_back({wake_fd_, POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const Client& c : clients)
      fds.push_back({c.fd, static_cast<short>(c.out.empty() ? POLLIN : (POLLIN | POLLOUT)), 0});
    // Wake at least every second to close idle clients.
    const int rc = poll(fds.data(), fds.size(), 1000);
    if (rc < 0 && errno != EINTR) break;
    if (fds[0].revents & POLLIN) break;  // Stop()

    if (fds[1].revents & POLLIN) {
      for (;;) {
        int cfd = accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (cfd < 0) break;  // EAGAIN: no more pending
        bump(&Stats::connections);
        Client c;
        c.fd = cfd;
        c.last_activity = Clock::now();
        Result<PeerCredentials> peer = ReadPeerCredentials(cfd);
        if (!peer || !IsPeerAuthorised(*peer, daemon_uid, group_gid_)) {
          bump(&Stats::rejected_peers);
          c.out = FormatErrorReply("permission denied") + "\n";
          c.close_after_flush = true;
        } else if (clients.size() >= static_cast<std::size_t>(options_.max_clients)) {
          bump(&Stats::refused_busy);
          c.out = FormatErrorReply("busy: too many connections") + "\n";
          c.close_after_flush = true;
        } else {
          c.peer = std::move(peer).value();
        }
        // Try to send the refusal now; either way the client is dropped at once
        // if refused, so refused peers cannot pile up.
        if (c.close_after_flush) {
          [[maybe_unused]] ssize_t n = send(cfd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
          close(cfd);
          continue;
        }
        clients.push_back(std::move(c));
      }
    }

    const auto now = Clock::now();
    for (std::size_t k = 0; k < clients.size(); ++k) {
      Client& c = clients[k];
      const short revents = fds.size() > k + 2 ? fds[k + 2].revents : 0;
      bool drop = false;
      if (revents & POLLIN) {
        char buf[4096];
        ssize_t n = recv(c.fd, buf, sizeof buf, 0);
        if (n > 0) {
          c.last_activity = now;
          if (!c.close_after_flush) c.in.append(buf, static_cast<std::size_t>(n));
        } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
          // EOF: a final request without a newline still gets its answer.
          if (!c.in.empty() && !c.close_after_flush && c.in.size() <= max_line) {
            bump(&Stats::requests);
            std::string reply = HandleControlLine(c.in, status_.Get(), commands_, c.peer, max_line, handler_);
            if (reply.rfind("{\"ok\":false", 0) == 0) bump(&Stats::malformed);
            c.out += reply + "\n";
          }
          c.in.clear();
          c.close_after_flush = true;
        }
      } else if (revents & (POLLHUP | POLLERR | POLLNVAL)) {
        drop = true;
      }
      // Complete lines: one reply each, in order.
      std::size_t nl;
      while (!c.close_after_flush && (nl = c.in.find('\n')) != std::string::npos) {
        std::string_view line(c.in.data(), nl);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        bump(&Stats::requests);
        std::string reply;
        if (line.size() > max_line) {
          bump(&Stats::oversized);
          reply = FormatErrorReply("request longer than " + std::to_string(max_line) + " bytes");
          c.close_after_flush = true;
        } else {
          reply = HandleControlLine(line, status_.Get(), commands_, c.peer, max_line, handler_);
          if (reply.rfind("{\"ok\":false", 0) == 0) bump(&Stats::malformed);
        }
        c.out += reply + "\n";
        c.in.erase(0, nl + 1);
      }
      // A line that is already too long without its newline: refuse it now
      // rather than buffer an unbounded amount.
      if (!c.close_after_flush && c.in.size() > max_line) {
        bump(&Stats::oversized);
        c.out += FormatErrorReply("request longer than " + std::to_string(max_line) + " bytes") + "\n";
        c.in.clear();
        c.close_after_flush = true;
      }
      if (!c.out.empty()) {
        ssize_t n = send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) {
          c.out.erase(0, static_cast<std::size_t>(n));
          c.last_activity = now;
        } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
          drop = true;
        }
      }
      if (c.out.empty() && c.close_after_flush) drop = true;
      if (now - c.last_activity > idle) drop = true;
      if (drop) {
        close(c.fd);
        c.fd = -1;
      }
    }
    clients.erase(std::remove_if(clients.begin(), clients.end(), [](const Client& c) { return c.fd < 0; }),
                  clients.end());
  }
  for (Client& c : clients) close(c.fd);
}

Result<std::string> SendControlRequest(const std::string& socket_path, const std::string& request_line,
                                       std::chrono::milliseconds timeout) {
  Result<sockaddr_un> addr = MakeAddress(socket_path);
  if (!addr) return addr.error();
  int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return MakeError(Error::Code::kIo, Errno("socket"));
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  if (connect(fd, reinterpret_cast<const sockaddr*>(&*addr), sizeof(sockaddr_un)) != 0)
    return MakeError(Error::Code::kNotConnected,
                     Errno("connect " + socket_path) + " (is the daemon running? are you in its group?)");
  const auto deadline = Clock::now() + timeout;
  auto remaining_ms = [&] {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    return static_cast<int>(std::max<long long>(0, left));
  };
  const std::string out = request_line + "\n";
  std::size_t sent = 0;
  while (sent < out.size()) {
    pollfd p{fd, POLLOUT, 0};
    if (poll(&p, 1, remaining_ms()) <= 0)
      return MakeError(Error::Code::kTimeout, "control socket: sending the request timed out");
    ssize_t n = send(fd, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
    // The daemon may refuse a connection (permission denied, busy) by replying
    // at once and closing; the send then fails but the reply is already in
    // our receive queue, so read it rather than report a bare EPIPE.
    if (n < 0 && (errno == EPIPE || errno == ECONNRESET)) break;
    if (n < 0 && errno != EINTR && errno != EAGAIN) return MakeError(Error::Code::kIo, Errno("send to " + socket_path));
    if (n > 0) sent += static_cast<std::size_t>(n);
  }
  std::string reply;
  constexpr std::size_t kMaxReply = 1 << 16;
  for (;;) {
    if (std::size_t nl = reply.find('\n'); nl != std::string::npos) return reply.substr(0, nl);
    if (reply.size() > kMaxReply) return MakeError(Error::Code::kProtocol, "control socket: reply longer than 64 KiB");
    pollfd p{fd, POLLIN, 0};
    const int rc = poll(&p, 1, remaining_ms());
    if (rc == 0) return MakeError(Error::Code::kTimeout, "control socket: no reply in time");
    if (rc < 0 && errno != EINTR) return MakeError(Error::Code::kIo, Errno("poll"));
    char buf[4096];
    ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n < 0 && errno == ECONNRESET && reply.empty())
      return MakeError(Error::Code::kIo, "control socket: the daemon reset the connection");
    if (n == 0) {
      if (!reply.empty()) return reply;  // a reply without trailing newline
      return MakeError(Error::Code::kIo, "control socket: the daemon closed the connection");
    }
    if (n < 0 && errno != EINTR && errno != EAGAIN) return MakeError(Error::Code::kIo, Errno("recv"));
    if (n > 0) reply.append(buf, static_cast<std::size_t>(n));
  }
}

}  // namespace standcal::control
