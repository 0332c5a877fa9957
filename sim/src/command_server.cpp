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

using drivers::CommandOp;
using drivers::TemplateValue;
using drivers::TemplateValues;

namespace {
constexpr size_t kMaxRequest = 4096;

uint16_t CommandOf(CommandOp op) {
  switch (op) {
    case CommandOp::kEnable:
      return commands::kEnable;
    case CommandOp::kDisable:
      return commands::kDisable;
    case CommandOp::kStop:
      return commands::kStop;
    case CommandOp::kFaultReset:
      return commands::kFaultReset;
    case CommandOp::kEstopReset:
      return commands::kEstopReset;
    case CommandOp::kHome:
      return commands::kHome;
    default:
      return commands::kNone;
  }
}
// The simulator's status word has the flags at the default bit numbers;
// a description may put them elsewhere.
uint16_t Remap(uint16_t word, const drivers::StatusBits& to) {
  const int bits[] = {to.enabled, to.moving, to.in_position, to.fault, to.estop, to.limit, to.homed};
  uint16_t out = 0;
  for (int k = 0; k < 7; ++k)
    if (((word >> k) & 1) && bits[k] >= 0) out = static_cast<uint16_t>(out | (1u << bits[k]));
  return out;
}
double Wrap360(double deg) {
  double d = std::fmod(deg, 360.0);
  return d < 0 ? d + 360.0 : d;
}
}  // namespace

CommandServer::CommandServer(const CommandServerOptions& options, CommandPort& port)
    : o_(options), port_(port), address_(options.Address()) {}

CommandServer::~CommandServer() { Stop(); }

std::string CommandServer::EndpointLine() const {
  if (o_.transport == CommandServerOptions::Transport::kPty) return "command-serial " + pty_.slave_path();
  return "command-tcp 127.0.0.1:" + std::to_string(bound_port_);
}

CommandServerStats CommandServer::Stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

std::string CommandServer::ErrorReply(long code, const std::string& text) const {
  if (o_.set.errors.empty()) return "";
  TemplateValues v;
  if (address_ >= 0) v.Set(TemplateValue::kAddress, static_cast<double>(address_));
  v.Set(TemplateValue::kCode, static_cast<double>(code));
  v.text = text;
  auto r = o_.set.errors.front().reply.Format(v);
  return r.ok() ? *r : "";
}

CommandServer::Answer CommandServer::Handle(const std::string& line) {
  Answer a;
  const drivers::CommandSet& set = o_.set;
  std::lock_guard lock(stats_mutex_);
  ++stats_.requests;
  int found = -1;
  TemplateValues in;
  for (size_t i = 0; i < drivers::kCommandOps && found < 0; ++i) {
    if (!set.ops[i].present) continue;
    TemplateValues v;
    if (set.ops[i].send.Match(line, v, nullptr)) {
      found = static_cast<int>(i);
      in = v;
    }
  }
  // A request for another station on a multi-drop line is not ours to answer.
  if (found >= 0 && in.Has(TemplateValue::kAddress) && in.Get(TemplateValue::kAddress) != static_cast<double>(address_))
    return a;
  const CommandPort::Faults f = port_.NextRequest();
  if (f.drop) {
    ++stats_.dropped;
    return a;
  }
  std::string reply;
  if (found < 0) {
    ++stats_.unknown_requests;
    reply = ErrorReply(1, "unknown command");
    if (reply.empty()) return a;
    ++stats_.error_replies;
  } else if (f.refuse) {
    reply = ErrorReply(2, "refused (simulator knob exception_replies)");
    if (reply.empty()) return a;
    ++stats_.error_replies;
  } else {
    const auto op = static_cast<CommandOp>(found);
    std::string rejected;
    TemplateValues out;
    if (address_ >= 0) out.Set(TemplateValue::kAddress, static_cast<double>(address_));
    switch (op) {
      case CommandOp::kMove: {
        double al = in.Get(TemplateValue::kAlpha), be = in.Get(TemplateValue::kBeta);
        const drivers::ValueConverter* c = set.op(op).send.ConverterOf(TemplateValue::kAlpha);
        // A scaled-binary angle is modulo 360: the stand is given [0, 360).
        if (c && c->Wraps()) {
          al = Wrap360(al);
          be = Wrap360(be);
        }
        rejected = port_.Move(al, be);
        break;
      }
      case CommandOp::kReadEncoders:
      case CommandOp::kReadStatus:
      case CommandOp::kReadState: {
        const auto [al, be] = port_.Encoders();
        const auto [word, fault] = port_.Status();
        const drivers::ValueConverter* sc = set.op(op).reply.ConverterOf(TemplateValue::kStatus);
        const bool tokens = sc && sc->kind == drivers::ValueConverter::Kind::kTokens;
        out.Set(TemplateValue::kAlpha, al);
        out.Set(TemplateValue::kBeta, be);
        out.Set(TemplateValue::kStatus, tokens ? word : Remap(word, set.status_bits));
        out.Set(TemplateValue::kFaultCode, fault);
        break;
      }
      default:
        rejected = port_.Command(CommandOf(op));
        break;
    }
    if (!rejected.empty()) {
      reply = ErrorReply(3, rejected);
      if (reply.empty()) return a;
      ++stats_.error_replies;
    } else {
      auto r = set.op(op).reply.Format(out);
      if (!r.ok() && out.Has(TemplateValue::kAlpha)) {
        // An encoder a little below 0 (an overshoot) on an unsigned converter
        // reads as the same attitude just under 360.
        out.Set(TemplateValue::kAlpha, Wrap360(out.Get(TemplateValue::kAlpha)));
        out.Set(TemplateValue::kBeta, Wrap360(out.Get(TemplateValue::kBeta)));
        r = set.op(op).reply.Format(out);
      }
      if (!r.ok()) {
        spdlog::warn("standsim: command set {}: cannot format the {} reply: {}", set.name, drivers::ToString(op),
                     r.error().message);
        return a;
      }
      reply = *r;
      ++stats_.replies;
    }
  }
  if (f.garble && !reply.empty()) {
    reply[reply.size() / 2] = static_cast<char>(0xFF);
    ++stats_.garbled;
  }
  a.reply = true;
  a.bytes = reply + set.reply_terminator;
  a.delay_ms = f.delay_ms;
  return a;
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
  if (auto e = o_.Validate(); !e.empty()) return e;
  if (o_.transport == CommandServerOptions::Transport::kPty) {
    if (auto e = pty_.Open(115200); !e.empty()) return "command pty: " + e;
    clients_.push_back({pty_.master(), ""});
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

void CommandServer::ServeBytes(Client& c) {
  const std::string& term = o_.set.send_terminator;
  size_t at;
  while ((at = c.in.find(term)) != std::string::npos) {
    const std::string line = c.in.substr(0, at);
    c.in.erase(0, at + term.size());
    const Answer a = Handle(line);
    if (!a.reply) continue;
    if (a.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(a.delay_ms));
    const auto* p = reinterpret_cast<const uint8_t*>(a.bytes.data());
    if (o_.transport == CommandServerOptions::Transport::kPty)
      (void)pty_.WriteSome(p, a.bytes.size());
    else
      (void)::send(c.fd, p, a.bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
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
          clients_.push_back({fd, ""});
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
