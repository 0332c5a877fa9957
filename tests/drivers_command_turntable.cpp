// CommandTurntable against hand-written peers over a real TCP socket and a
// real pseudo-terminal: the bytes of a manual's examples, error replies,
// lost, late and garbled replies. The peers answer with literal strings, so
// these tests do not depend on the simulator reading the same description.
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "drivers_test_util.hpp"
#include "standcal/config/section.hpp"
#include "standcal/drivers/command_turntable.hpp"
#include "standcal/drivers/factory.hpp"

using namespace standcal;
using namespace standcal::drivers;
using namespace std::chrono_literals;
using drivertest::RequireOk;

namespace {

// What the peer does with one request line.
struct Reply {
  std::optional<std::string> bytes;  // nullopt: no reply
  std::chrono::milliseconds delay{0};
};
using Handler = std::function<Reply(const std::string& line, int n)>;

// A line-oriented peer in its own thread, on 127.0.0.1 TCP or on a pty
// master. Lines end with `term`; each reply is written as given.
class LinePeer {
 public:
  static std::unique_ptr<LinePeer> Tcp(std::string term, Handler h) {
    auto p = std::unique_ptr<LinePeer>(new LinePeer(std::move(term), std::move(h)));
    p->listen_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::bind(p->listen_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    REQUIRE(::listen(p->listen_, 4) == 0);
    socklen_t al = sizeof a;
    ::getsockname(p->listen_, reinterpret_cast<sockaddr*>(&a), &al);
    p->port = ntohs(a.sin_port);
    p->thread_ = std::thread([q = p.get()] { q->Run(); });
    return p;
  }
  static std::unique_ptr<LinePeer> Pty(std::string term, Handler h) {
    auto p = std::unique_ptr<LinePeer>(new LinePeer(std::move(term), std::move(h)));
    int slave = -1;
    char name[128];
    REQUIRE(::openpty(&p->master_, &slave, name, nullptr, nullptr) == 0);
    termios t{};
    ::tcgetattr(slave, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(slave, TCSANOW, &t);
    p->slave_keep_ = slave;  // kept open so the line never hangs up
    p->device = name;
    p->thread_ = std::thread([q = p.get()] { q->Run(); });
    return p;
  }
  ~LinePeer() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int fd : {listen_, conn_, master_, slave_keep_})
      if (fd >= 0) ::close(fd);
  }
  std::vector<std::string> Requests() const {
    std::lock_guard l(mu_);
    return requests_;
  }
  int connections() const { return connections_; }

  int port = 0;
  std::string device;

 private:
  LinePeer(std::string term, Handler h) : term_(std::move(term)), handler_(std::move(h)) {}
  void Run() {
    std::string in;
    while (!stop_) {
      int fd;
      {
        std::lock_guard l(mu_);
        fd = master_ >= 0 ? master_ : conn_;
      }
      if (fd < 0) {
        pollfd p{listen_, POLLIN, 0};
        if (::poll(&p, 1, 20) > 0) {
          const int c = ::accept4(listen_, nullptr, nullptr, SOCK_CLOEXEC);
          std::lock_guard l(mu_);
          conn_ = c;
          ++connections_;
          in.clear();
        }
        continue;
      }
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) {
        // A waiting client that reconnected: take the new connection.
        if (listen_ >= 0) {
          pollfd q{listen_, POLLIN, 0};
          if (::poll(&q, 1, 0) > 0) Drop();
        }
        continue;
      }
      char buf[512];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) {
        if (master_ < 0) Drop();
        continue;
      }
      in.append(buf, static_cast<size_t>(n));
      size_t at;
      while ((at = in.find(term_)) != std::string::npos) {
        const std::string line = in.substr(0, at);
        in.erase(0, at + term_.size());
        int count;
        {
          std::lock_guard l(mu_);
          requests_.push_back(line);
          count = static_cast<int>(requests_.size());
        }
        const Reply r = handler_(line, count);
        if (r.delay.count() > 0) std::this_thread::sleep_for(r.delay);
        if (r.bytes) Write(fd, *r.bytes);
      }
    }
  }
  // A socket the client closed must not raise SIGPIPE: the late reply is lost.
  void Write(int fd, const std::string& b) {
    if (master_ >= 0)
      (void)::write(fd, b.data(), b.size());
    else
      (void)::send(fd, b.data(), b.size(), MSG_NOSIGNAL);
  }
  void Drop() {
    std::lock_guard l(mu_);
    if (conn_ >= 0) ::close(conn_);
    conn_ = -1;
  }

  std::string term_;
  Handler handler_;
  int listen_ = -1, conn_ = -1, master_ = -1, slave_keep_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  mutable std::mutex mu_;
  std::vector<std::string> requests_;
  std::thread thread_;
};

// The manual's addressed set with 16-bit angle words ("@8POS R2" answered
// "@8<ACK>528F,FE02"), written inline as a user would.
const char* kAddressed16 = R"(
name: manual-16
terminators: {send: "\r\n", reply: "\r\n"}
reply_timeout_ms: 150
retries: 1
address: 8
prefix: {send: "@{address}", reply: "@{address}"}
converters:
  angle: {type: binary_angle, bits: 16}
  status: {type: hex, digits: 4}
operations:
  enable:        {send: "ENA",                  reply: "\x06"}
  move:          {send: "POS A{alpha},B{beta}", reply: "\x06"}
  stop:          {send: "STP",                  reply: "\x06"}
  read_encoders: {send: "POS R2",               reply: "\x06{alpha},{beta}"}
  read_status:   {send: "STA",                  reply: "\x06{status}"}
  fault_reset:   {send: "CLR",                  reply: "\x06"}
errors:
  - {reply: "\x15{code}", text: NAK, codes: {3: refused}}
)";

TurntableOptions Options(const std::string& description) {
  TurntableOptions o;
  o.protocol = TurntableProtocol::kCommand;
  o.command.set = CommandSet::FromYaml(config::Section::LoadString(description, "inline.yaml"));
  o.deadband_deg = 0.01;
  o.poll_interval_ms = 5;
  o.reconnect = {20, 100, 3};
  return o;
}
TurntableOptions TcpOptions(const std::string& description, int port) {
  TurntableOptions o = Options(description);
  o.command.transport = CommandOptions::Transport::kTcp;
  o.command.port = port;
  return o;
}

}  // namespace

TEST_CASE("command set over TCP: the manual's reply decodes exactly", "[command][tcp]") {
  auto peer = LinePeer::Tcp("\r\n", [](const std::string& line, int) -> Reply {
    if (line == "@8POS R2")
      return {
          "@8\x06"
          "528F,FE02\r\n"};
    if (line == "@8STA")
      return {
          "@8\x06"
          "0005\r\n"};
    return {
        "@8\x15"
        "1\r\n"};
  });
  auto tt = MakeTurntable(TcpOptions(kAddressed16, peer->port));
  CHECK(tt->Describe() == "command set manual-16 over tcp 127.0.0.1:" + std::to_string(peer->port) + ", address 8");
  RequireOk(tt->Connect());
  auto a = tt->ReadAngles();
  RequireOk(a);
  CHECK(a->angles.alpha_deg == 0x528F * 360.0 / 65536);
  CHECK(a->angles.beta_deg == 0xFE02 * 360.0 / 65536);
  auto st = tt->ReadStatus();
  RequireOk(st);
  CHECK(st->enabled);
  CHECK(st->in_position);
  CHECK_FALSE(st->moving);
  CHECK(st->raw == 5);
  CHECK(peer->Requests() == std::vector<std::string>{"@8POS R2", "@8STA"});
  const IoStats s = tt->Stats();
  CHECK(s.reads_ok == 2);
  CHECK(s.errors == 0);
}

TEST_CASE("command set over TCP: a NAK is an error value with its text, not retried", "[command][tcp][faults]") {
  auto peer = LinePeer::Tcp("\r\n", [](const std::string&, int) -> Reply {
    return {
        "@8\x15"
        "3\r\n"};
  });
  CommandTurntable tt(TcpOptions(kAddressed16, peer->port));
  RequireOk(tt.Connect());
  auto st = tt.ReadStatus();
  REQUIRE_FALSE(st.ok());
  CHECK(st.error().code == Error::Code::kProtocol);
  CHECK_THAT(st.error().message, Catch::Contains("controller refused read_status ('@8STA'): NAK code 3 (refused)") &&
                                     Catch::Contains("reply '@8<NAK>3'"));
  CHECK(peer->Requests().size() == 1);
  auto e = tt.Enable();  // Enable reads the status first
  CHECK(e.error().code == Error::Code::kProtocol);
}

TEST_CASE("command set over TCP: a lost reply is retried on a new connection; its late copy is never taken",
          "[command][tcp][faults]") {
  auto peer = LinePeer::Tcp("\r\n", [&](const std::string&, int n) -> Reply {
    if (n == 1)
      return {
          "@8\x06"
          "4000,4000\r\n",
          450ms};  // 90, 90: after the 300 ms timeout
    return {
        "@8\x06"
        "8000,0000\r\n"};  // 180, 0
  });
  TurntableOptions o = TcpOptions(kAddressed16, peer->port);
  o.command.set.reply_timeout_ms = 300;
  CommandTurntable tt(o);
  RequireOk(tt.Connect());
  auto a = tt.ReadAngles();
  RequireOk(a);
  CHECK(a->angles.alpha_deg == 180.0);
  CHECK(a->angles.beta_deg == 0.0);
  const IoStats s = tt.Stats();
  CHECK(s.errors == 1);
  CHECK_THAT(s.last_error, Catch::Contains("no reply to '@8POS R2' within 300 ms"));
  CHECK(s.reconnects == 1);
  CHECK(peer->connections() == 2);
}

TEST_CASE("command set over TCP: garbled replies are retried, then reported with their bytes",
          "[command][tcp][faults]") {
  auto peer = LinePeer::Tcp("\r\n", [](const std::string&, int n) -> Reply {
    if (n == 1)
      return {
          "@8\x06"
          "52\xff"
          "F,FE02\r\n"};
    if (n == 2)
      return {
          "@8\x06"
          "528F,FE02\r\n"};
    return {
        "@9\x06"
        "528F,FE02\r\n"};  // another controller's address
  });
  CommandTurntable tt(TcpOptions(kAddressed16, peer->port));
  RequireOk(tt.Connect());
  RequireOk(tt.ReadAngles());
  CHECK(tt.Stats().errors == 1);
  auto b = tt.ReadAngles();
  REQUIRE_FALSE(b.ok());
  CHECK(b.error().code == Error::Code::kProtocol);
  CHECK_THAT(b.error().message, Catch::Contains("unexpected reply to read_encoders ('@8POS R2'): '@9<ACK>528F,FE02'") &&
                                    Catch::Contains("(2 attempts)"));
}

TEST_CASE("command set over TCP: output nobody asked for is discarded, not taken as a reply",
          "[command][tcp][faults]") {
  // The first reply comes with a second line behind it (a status with the
  // fault bit, as a controller that repeats itself would send).
  auto peer = LinePeer::Tcp("\r\n", [](const std::string&, int n) -> Reply {
    if (n == 1)
      return {
          "@8\x06"
          "0001\r\n"
          "@8\x06"
          "0008\r\n"};
    return {
        "@8\x06"
        "0001\r\n"};
  });
  CommandTurntable tt(TcpOptions(kAddressed16, peer->port));
  RequireOk(tt.Connect());
  RequireOk(tt.ReadStatus());
  auto st = tt.ReadStatus();
  RequireOk(st);
  CHECK_FALSE(st->fault);
  CHECK(tt.StaleBytes() == 9);
}

TEST_CASE("command set: no controller is kNotConnected after the back-off; the abort hook ends the wait",
          "[command][tcp][faults]") {
  int port;
  {
    auto peer = LinePeer::Tcp("\r\n", [](const std::string&, int) -> Reply { return {}; });
    port = peer->port;
  }  // closed: nothing listens on the port now
  TurntableOptions o = TcpOptions(kAddressed16, port);
  CommandTurntable tt(o);
  auto c = tt.Connect();
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == Error::Code::kNotConnected);
  CHECK_THAT(c.error().message, Catch::Contains("gave up after 3 attempts"));
  o.reconnect = {2000, 2000, 5};
  CommandTurntable slow(o);
  slow.SetAbortCheck([] { return true; });
  const auto t0 = std::chrono::steady_clock::now();
  auto r = slow.ReadStatus();
  CHECK(r.error().code == Error::Code::kCancelled);
  CHECK(std::chrono::steady_clock::now() - t0 < 1500ms);
}

TEST_CASE("command set over a pty: SCPI tokens, decimal degrees, enable and a move", "[command][pty]") {
  const std::string desc = std::string("kind: turntable-command-set\n") + R"(name: scpi-mini
terminators: {send: "\n", reply: "\n"}
reply_timeout_ms: 300
converters:
  angle: {type: decimal, decimals: 5}
  status: {type: tokens, tokens: {enabled: ENA, moving: MOV, in_position: INP, fault: FLT}, ignore: [IDLE]}
operations:
  enable: {send: ":OUTP ON;*OPC?", reply: "1"}
  move: {send: ":POS:A {alpha};:POS:B {beta};:MOVE;*OPC?", reply: "1"}
  stop: {send: ":STOP;*OPC?", reply: "1"}
  read_encoders: {send: ":POS?", reply: "{alpha},{beta}"}
  read_status: {send: ":STAT?", reply: "{status}"}
errors:
  - {reply: "ERR {code},\"{text}\""}
)";
  // A tiny stand: enabled after :OUTP ON, at the target two polls after :MOVE.
  std::mutex m;
  bool enabled = false;
  int polls_since_move = 100;
  std::string target = "0.00000,0.00000";
  auto peer = LinePeer::Pty("\n", [&](const std::string& line, int) -> Reply {
    std::lock_guard l(m);
    if (line == ":OUTP ON;*OPC?") {
      enabled = true;
      return {"1\n"};
    }
    if (line == ":STAT?") {
      ++polls_since_move;
      if (!enabled) return {"IDLE\n"};
      return {polls_since_move < 3 ? "ENA,MOV\n" : "ENA,INP\n"};
    }
    if (line == ":POS?") return {(polls_since_move < 3 ? std::string("1.00000,2.00000") : target) + "\n"};
    if (line.rfind(":POS:A ", 0) == 0) {
      if (!enabled) return {"ERR -221,\"Settings conflict\"\n"};
      const auto a = line.substr(7, line.find(';') - 7);
      const auto b0 = line.find(":POS:B ") + 7;
      target = a + "," + line.substr(b0, line.find(';', b0) - b0);
      polls_since_move = 0;
      return {"1\n"};
    }
    return {"ERR -113,\"Undefined header\"\n"};
  });
  TurntableOptions o = Options(desc);
  o.command.transport = CommandOptions::Transport::kSerial;
  o.command.serial.device = peer->device;
  o.command.serial_transport = TransportKind::kTermios;
  o.command.serial.baud = 115200;
  CommandTurntable tt(o);
  RequireOk(tt.Connect());
  auto st = tt.ReadStatus();
  RequireOk(st);
  CHECK_FALSE(st->enabled);
  RequireOk(tt.Enable());
  auto mv = tt.MoveTo({12.5, 270.25});
  RequireOk(mv);
  CHECK(mv->reached.angles.alpha_deg == 12.5);
  CHECK(mv->reached.angles.beta_deg == 270.25);
  CHECK(mv->attempts == 1);
  const auto reqs = peer->Requests();
  CHECK(std::find(reqs.begin(), reqs.end(), ":POS:A 12.50000;:POS:B 270.25000;:MOVE;*OPC?") != reqs.end());
}
