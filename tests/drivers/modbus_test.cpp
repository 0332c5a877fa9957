// ModbusTurntable without a simulator: connection failures, back-off bounds,
// argument checks. (Protocol behaviour is tested against standsim.)
#include <catch2/catch.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>

#include "standcal/drivers/modbus_turntable.hpp"

using namespace standcal;
using namespace standcal::drivers;
using namespace std::chrono_literals;

namespace {
// A loopback port nobody listens on.
int ClosedPort() {
  int s = ::socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(s >= 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  socklen_t len = sizeof a;
  REQUIRE(::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0);
  ::close(s);
  return ntohs(a.sin_port);
}
}  // namespace

TEST_CASE("modbus: connection refused is an error value after bounded back-off", "[modbus]") {
  TurntableOptions o;
  o.tcp.port = ClosedPort();
  o.reconnect = {50, 100, 3};
  ModbusTurntable tt(o);
  const auto t0 = std::chrono::steady_clock::now();
  auto s = tt.Connect();
  const auto took = std::chrono::steady_clock::now() - t0;
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kNotConnected);
  CHECK_THAT(s.error().message, Catch::Contains("modbus-tcp 127.0.0.1:" + std::to_string(o.tcp.port)) &&
                                    Catch::Contains("gave up after 3 attempts"));
  CHECK(took >= 150ms);  // 50 + 100 ms of back-off
  CHECK(took < 5s);
  CHECK_FALSE(tt.IsConnected());
  // Every operation fails the same way, no throw.
  auto r = tt.ReadAngles();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kNotConnected);
  CHECK_FALSE(tt.ReadStatus().ok());
  CHECK_FALSE(tt.Stop().ok());
  CHECK_FALSE(tt.MoveTo({1, 2}).ok());
  CHECK(tt.Stats().errors >= 5);
  CHECK(tt.Stats().reconnects == 0);
}

TEST_CASE("modbus: the abort hook ends the reconnect back-off", "[modbus]") {
  TurntableOptions o;
  o.tcp.port = ClosedPort();
  o.reconnect = {2000, 2000, 10};
  ModbusTurntable tt(o);
  int calls = 0;
  tt.SetAbortCheck([&] { return ++calls > 3; });
  const auto t0 = std::chrono::steady_clock::now();
  auto r = tt.ReadAngles();
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kCancelled);
  CHECK(std::chrono::steady_clock::now() - t0 < 1500ms);
}

TEST_CASE("modbus: RTU device missing, invalid options, rs485 on a pty", "[modbus]") {
  TurntableOptions o;
  o.transport = ModbusTransport::kRtu;
  o.rtu.device = "/dev/ttyNOPE-standcal";
  o.reconnect = {1, 1, 1};
  ModbusTurntable missing(o);
  auto s = missing.Connect();
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kNotConnected);
  CHECK_THAT(s.error().message, Catch::Contains("/dev/ttyNOPE-standcal"));

  TurntableOptions bad;
  bad.deadband_deg = 0;
  CHECK_THAT(bad.Validate().error().message, Catch::Contains("deadband_deg"));
  ModbusTurntable invalid(bad);
  auto e = invalid.Connect();
  REQUIRE_FALSE(e.ok());
  CHECK(e.error().code == Error::Code::kInvalidArgument);

  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  REQUIRE(master >= 0);
  REQUIRE(::grantpt(master) == 0);
  REQUIRE(::unlockpt(master) == 0);
  o.rtu.device = ::ptsname(master);
  o.rtu.rs485 = true;
  ModbusTurntable rs485(o);
  auto r = rs485.Connect();
  REQUIRE_FALSE(r.ok());
  CHECK_THAT(r.error().message, Catch::Contains("RS-485"));
  o.rtu.rs485 = false;  // the default: a pty works
  ModbusTurntable plain(o);
  CHECK(plain.Connect().ok());
  CHECK(plain.IsConnected());
  ::close(master);
}

TEST_CASE("modbus: targets that do not fit the registers fail before any I/O", "[modbus]") {
  TurntableOptions o;
  o.tcp.port = ClosedPort();
  o.reconnect = {1, 1, 1};
  o.registers.alpha_target.type = RegType::kInt16;  // 360 deg = 3.6e6 counts does not fit
  ModbusTurntable tt(o);
  auto r = tt.MoveTo({360, 0});
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kInvalidArgument);
  CHECK_THAT(r.error().message, Catch::Contains("alpha target") && Catch::Contains("int16"));
  auto n = tt.MoveTo({std::nan(""), 0});
  REQUIRE_FALSE(n.ok());
  CHECK(n.error().code == Error::Code::kInvalidArgument);
  CHECK(tt.Stats().errors == 0);  // nothing was sent
}
