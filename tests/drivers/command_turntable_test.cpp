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

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <future>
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
  // `raw`: bytes that are a command on their own, without a terminator
  // (PI GCS's single-character commands).
  static std::unique_ptr<LinePeer> Pty(std::string term, Handler h, std::string raw = "") {
    auto p = std::unique_ptr<LinePeer>(new LinePeer(std::move(term), std::move(h)));
    p->raw_ = std::move(raw);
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
      while (!in.empty()) {
        std::string line;
        if (!raw_.empty() && raw_.find(in[0]) != std::string::npos) {
          line = in.substr(0, 1);
          in.erase(0, 1);
        } else if ((at = in.find(term_)) != std::string::npos) {
          line = in.substr(0, at);
          in.erase(0, at + term_.size());
        } else {
          break;
        }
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
  std::string raw_;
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

TEST_CASE("command set over TCP: a NAK is a refusal with the controller's text, not retried",
          "[command][tcp][faults]") {
  auto peer = LinePeer::Tcp("\r\n", [](const std::string&, int) -> Reply {
    return {
        "@8\x15"
        "3\r\n"};
  });
  CommandTurntable tt(TcpOptions(kAddressed16, peer->port));
  RequireOk(tt.Connect());
  auto st = tt.ReadStatus();
  REQUIRE_FALSE(st.ok());
  CHECK(st.error().code == Error::Code::kRefused);
  CHECK_THAT(st.error().message, Catch::Contains("controller refused read_status ('@8STA'): NAK code 3 (refused)") &&
                                     Catch::Contains("reply '@8<NAK>3'") && Catch::Contains("class refused"));
  CHECK(peer->Requests().size() == 1);
  auto e = tt.Enable();  // Enable reads the status first
  CHECK(e.error().code == Error::Code::kRefused);
}

TEST_CASE("command set over TCP: a lost reply is retried on a new connection, its late copy is never taken",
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
  // A protocol error names the description, the operation and the bytes.
  CHECK_THAT(b.error().message, Catch::Contains("the reply to read_encoders ('@8POS R2') does not match the "
                                                "description inline.yaml: got '@9<ACK>528F,FE02'") &&
                                    Catch::Contains("reply from address 9") && Catch::Contains("(2 attempts)"));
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

TEST_CASE("command set: no controller is kNotConnected after the back-off, the abort hook ends the wait",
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

namespace {
// The controller of a vendor datasheet: one axis per command ("MA <axis>
// <deg>" -> "OK", "PA <axis>" -> "PA1=+123.45678"), a status word with
// per-axis bits (0/1 an axis moving, 2/3 an axis in position, 4 enabled),
// errors "ER nn TEXT": 05 BUSY passes, 09 OUT OF RANGE is refused, 99 is fatal.
const char* kPerAxis = R"(name: datasheet-per-axis
terminators: {send: "\r", reply: "\r\n"}
reply_timeout_ms: 200
retries: 1
axes: {alpha: 1, beta: 2}
transient_retry: {attempts: 3, initial_ms: 5, max_ms: 20}
converters:
  angle: {type: decimal, decimals: 5, plus_sign: true}
  status: {type: hex, digits: 4}
  code: {type: integer, digits: 2}
status_flags:
  enabled: 4
  moving: any(0, 1)
  in_position: all(2, 3)
operations:
  enable: {send: "EN", reply: "OK"}
  move: {each_axis: true, send: "MA {axis} {angle}", reply: "OK"}
  stop: {send: "ST", reply: "OK"}
  read_encoders: {each_axis: true, send: "PA {axis}", reply: "PA{axis}={angle}"}
  read_status: {send: "SW", reply: "SW={status}"}
errors:
  - reply: "ER {code} {text}"
    text: controller error
    codes: {5: {text: busy, class: transient}, 9: out of range, 99: {text: drive failure, class: fatal}}
)";
}  // namespace

TEST_CASE("per-axis commands over TCP: one exchange per axis, the manual's bytes, both axes judged", "[command][tcp]") {
  std::mutex m;
  std::string a = "+0.00000", b = "+0.00000";
  int status_polls = 0;
  auto peer = LinePeer::Tcp("\r", [&](const std::string& line, int) -> Reply {
    std::lock_guard l(m);
    if (line == "EN") return {"OK\r\n"};
    if (line.rfind("MA 1 ", 0) == 0) {
      a = line.substr(5);
      status_polls = 0;
      return {"OK\r\n"};
    }
    if (line.rfind("MA 2 ", 0) == 0) {
      b = line.substr(5);
      return {"OK\r\n"};
    }
    if (line == "PA 1") return {"PA1=" + a + "\r\n"};
    if (line == "PA 2") return {"PA2=" + b + "\r\n"};
    // The outer axis arrives at once, the inner one only on the fourth
    // poll: a one-bit "moving" would call the move done too early.
    if (line == "SW") return {++status_polls < 4 ? "SW=0016\r\n" : "SW=001C\r\n"};
    return {"ER 01 UNKNOWN\r\n"};
  });
  TurntableOptions o = TcpOptions(kPerAxis, peer->port);
  o.move_start_grace_ms = 0;
  CommandTurntable tt(o);
  RequireOk(tt.Connect());
  RequireOk(tt.Enable());
  auto mv = tt.MoveTo({123.45678, 7.5});
  RequireOk(mv);
  CHECK(mv->attempts == 1);
  CHECK(mv->reached.angles.alpha_deg == Approx(123.45678));
  CHECK(mv->reached.angles.beta_deg == 7.5);
  const auto reqs = peer->Requests();
  CHECK(std::find(reqs.begin(), reqs.end(), "MA 1 +123.45678") != reqs.end());
  CHECK(std::find(reqs.begin(), reqs.end(), "MA 2 +7.50000") != reqs.end());
  CHECK(status_polls >= 4);  // it waited for both axes
}

TEST_CASE("per-axis commands: errors by class — BUSY passes, OUT OF RANGE is refused, 99 is fatal",
          "[command][tcp][faults]") {
  std::atomic<int> busy{2};
  std::atomic<bool> refuse{false}, fatal{false};
  auto peer = LinePeer::Tcp("\r", [&](const std::string& line, int) -> Reply {
    if (line.rfind("MA ", 0) == 0) {
      if (busy > 0) {
        --busy;
        return {"ER 05 BUSY\r\n"};
      }
      if (refuse) return {"ER 09 OUT OF RANGE\r\n"};
      if (fatal) return {"ER 99 DRIVE FAILURE\r\n"};
      return {"OK\r\n"};
    }
    if (line == "PA 1") return {"PA1=+10.00000\r\n"};
    if (line == "PA 2") return {"PA2=+20.00000\r\n"};
    if (line == "SW") return {"SW=001C\r\n"};
    return {"OK\r\n"};
  });
  TurntableOptions o = TcpOptions(kPerAxis, peer->port);
  CommandTurntable tt(o);
  RequireOk(tt.Connect());
  // Two BUSY replies: asked again after the back-off, then done.
  RequireOk(tt.MoveTo({10, 20}));
  CHECK(busy == 0);
  CHECK(tt.Stats().errors == 0);
  // OUT OF RANGE: refused at once with the controller's own text, not re-sent.
  refuse = true;
  const size_t before = peer->Requests().size();
  auto r = tt.MoveTo({10, 20});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kRefused);
  CHECK_THAT(r.error().message,
             Catch::Contains("controller refused move (operations.move (alpha): 'MA 1 +10.00000')") &&
                 Catch::Contains("controller error code 9 (out of range): OUT OF RANGE") &&
                 Catch::Contains("class refused"));
  int sent = 0;
  const auto reqs = peer->Requests();
  for (size_t i = before; i < reqs.size(); ++i) sent += reqs[i].rfind("MA ", 0) == 0;
  CHECK(sent == 1);
  // Busy for longer than transient_retry: kBusy with the text.
  refuse = false;
  busy = 10;
  auto b = tt.MoveTo({10, 20});
  REQUIRE_FALSE(b.ok());
  CHECK(b.error().code == Error::Code::kBusy);
  CHECK_THAT(b.error().message, Catch::Contains("BUSY") && Catch::Contains("still after 3 attempts"));
  busy = 0;
  fatal = true;
  auto f = tt.MoveTo({10, 20});
  REQUIRE_FALSE(f.ok());
  CHECK(f.error().code == Error::Code::kFatal);
  CHECK_THAT(f.error().message, Catch::Contains("DRIVE FAILURE") && Catch::Contains("class fatal"));
  CHECK(peer->connections() == 1);  // refusals are answers: the link stays up
}

TEST_CASE("SCPI style over TCP: silent set commands, the error queue, *OPC? waits and Stop() cuts it short",
          "[command][tcp][faults]") {
  const char* desc = R"(name: scpi-queue
terminators: {send: "\n", reply: "\n"}
reply_timeout_ms: 200
retries: 2
axes: {alpha: "1", beta: "2"}
transient_retry: {attempts: 3, initial_ms: 5, max_ms: 20}
converters:
  angle: {type: nr3, decimals: 8}
  register: {type: integer}
status_flags:
  moving: 8
operations:
  move:
    - {each_axis: true, send: ":POS{axis}:ANGL {angle}", silent: true}
    - {send: ":POS:MOVE", silent: true, check_errors: true}
    - {send: "*OPC?", reply: "1", await_motion: true, timeout_ms: 5000}
  stop: {send: ":POS:STOP", silent: true}
  read_encoders: {each_axis: true, send: ":POS{axis}:ANGL?", reply: "{angle}"}
  read_status: {send: ":STAT:OPER:COND?", reply: "{status:register}"}
error_queue:
  send: "SYST:ERR?"
  reply: "{code},\"{text}\""
  codes: {-222: data out of range, 100: {text: axis busy, class: transient}}
)";
  std::mutex m;
  std::vector<std::pair<long, std::string>> queue;
  std::string a = "+0.00000000E+00", b = "+0.00000000E+00";
  std::atomic<int> opc_delay_ms{0};
  std::atomic<bool> refuse{false};
  std::atomic<int> busy{0};
  auto peer = LinePeer::Tcp("\n", [&](const std::string& line, int) -> Reply {
    std::lock_guard l(m);
    if (line == "SYST:ERR?") {
      if (queue.empty()) return {"0,\"No error\"\n"};
      auto e = queue.front();
      queue.erase(queue.begin());
      return {std::to_string(e.first) + ",\"" + e.second + "\"\n"};
    }
    if (line.rfind(":POS1:ANGL ", 0) == 0) a = line.substr(11);
    if (line.rfind(":POS2:ANGL ", 0) == 0) b = line.substr(11);
    if (line == ":POS:MOVE") {
      if (busy > 0) {
        --busy;
        queue.push_back({100, "Axis busy"});
      } else if (refuse) {
        queue.push_back({-222, "Data out of range"});
      }
      return {};
    }
    if (line == "*OPC?") return {"1\n", std::chrono::milliseconds(opc_delay_ms.load())};
    if (line == ":POS1:ANGL?") return {a + "\n"};
    if (line == ":POS2:ANGL?") return {b + "\n"};
    if (line == ":STAT:OPER:COND?") return {"0\n"};
    return {};  // set commands: silence
  });
  CommandTurntable tt(TcpOptions(desc, peer->port));
  RequireOk(tt.Connect());
  auto mv = tt.MoveTo({123.456789, 0.5});
  RequireOk(mv);
  CHECK(mv->reached.angles.alpha_deg == Approx(123.456789).epsilon(1e-12));
  CHECK(mv->attempts == 1);
  {
    const auto reqs = peer->Requests();
    CHECK(std::count(reqs.begin(), reqs.end(), ":POS1:ANGL +1.23456789E+02") == 1);  // never re-sent
    CHECK(std::count(reqs.begin(), reqs.end(), "*OPC?") == 1);
  }
  // A refused move: the queue's text, the refusal class.
  refuse = true;
  auto r = tt.MoveTo({10, 20});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kRefused);
  CHECK_THAT(r.error().message, Catch::Contains("error queue code -222 (data out of range): Data out of range") &&
                                    Catch::Contains("':POS:MOVE'"));
  refuse = false;
  // "Axis busy" from the queue is transient: the command is sent again (not blindly: the controller said so).
  busy = 1;
  RequireOk(tt.MoveTo({10, 20}));
  // *OPC? held for a long move: Stop() from another thread ends the wait at once.
  opc_delay_ms = 3000;
  auto move = std::async(std::launch::async, [&] { return tt.MoveTo({300, 200}); });
  REQUIRE(drivertest::WaitFor([&] {
    const auto reqs = peer->Requests();
    return std::count(reqs.begin(), reqs.end(), "*OPC?") == 3;
  }));
  const auto t0 = std::chrono::steady_clock::now();
  RequireOk(tt.Stop());
  auto c = move.get();
  REQUIRE_FALSE(c.ok());
  CHECK(c.error().code == Error::Code::kCancelled);
  CHECK(std::chrono::steady_clock::now() - t0 < 1500ms);
}

TEST_CASE("PI GCS style over a pty: replies of several lines, an unterminated #5, the motion word per axis",
          "[command][pty]") {
  const std::string desc = R"(name: gcs-mini
terminators: {send: "\n", reply: "\n"}
reply_timeout_ms: 300
axes: {alpha: "1", beta: "2"}
converters:
  angle: {type: decimal, decimals: 4}
  motion: {type: hex}
bits:
  a_moving: {word: motion, bit: 0, axis: alpha}
  b_moving: {word: motion, bit: 1, axis: beta}
status_flags:
  moving: any(a_moving, b_moving)
operations:
  move: {each_axis: true, send: "MOV {axis} {angle}", silent: true, check_errors: true}
  stop: {send: "STP", silent: true}
  read_encoders: {send: "POS? 1 2", reply: ["1={alpha} ", "2={beta}"]}
  read_status: {send: "\x05", terminate: false, reply: "{status.motion:motion}"}
error_queue: {send: "ERR?", reply: "{code}", codes: {7: position out of limits}}
)";
  std::mutex m;
  std::string a = "0.0000", b = "0.0000";
  int polls = 0;
  // "\x05" comes without a terminator: the peer answers the byte at once.
  auto peer = LinePeer::Pty(
      "\n",
      [&](const std::string& line, int) -> Reply {
        std::lock_guard l(m);
        if (line == "\x05") return {++polls < 3 ? "2\n" : "0\n"};  // the second axis in motion for two polls
        if (line.rfind("MOV 1 ", 0) == 0) a = line.substr(6);
        if (line.rfind("MOV 2 ", 0) == 0) {
          b = line.substr(6);
          polls = 0;
        }
        if (line == "POS? 1 2") return {"1=" + a + " \n2=" + b + "\n"};
        if (line == "ERR?") return {"0\n"};
        return {};
      },
      "\x05");
  TurntableOptions o = Options(desc);
  o.command.transport = CommandOptions::Transport::kSerial;
  o.command.serial.device = peer->device;
  o.command.serial_transport = TransportKind::kTermios;
  o.command.serial.baud = 115200;
  o.move_start_grace_ms = 0;
  CommandTurntable tt(o);
  RequireOk(tt.Connect());
  auto mv = tt.MoveTo({12.5, 270.25});
  RequireOk(mv);
  CHECK(mv->reached.angles.beta_deg == 270.25);
  CHECK(polls >= 3);  // moving until the word said both axes stopped
  auto e = tt.ReadAngles();
  RequireOk(e);
  CHECK(e->angles.alpha_deg == 12.5);
}
