// The endpoint lines standsim prints and their one parser (sim::Endpoints):
// what every launcher (the daemon's simulated backend, the tests) reads.
#include <catch2/catch.hpp>

#include "standcal/sim/endpoints.hpp"

using standcal::sim::Endpoints;
using standcal::sim::Transport;

TEST_CASE("endpoints: Modbus, command-set and block lines round-trip through Lines() and Parse()") {
  Endpoints e;
  e.tcp_port = 1502;
  e.block_path = "/dev/pts/7";
  CHECK_FALSE(e.HasCommand());
  CHECK(e.Lines() == std::vector<std::string>{"modbus-tcp 127.0.0.1:1502", "block-serial /dev/pts/7"});
  e.command_tcp_port = 1503;
  REQUIRE(e.HasCommand());
  const auto lines = e.Lines();
  REQUIRE(lines.size() == 3);
  CHECK(lines[1] == "command-tcp 127.0.0.1:1503");

  Endpoints read;
  for (const auto& l : lines) CHECK(read.Parse(l));
  CHECK(read.Complete());
  CHECK(read.command_tcp_port == 1503);
  CHECK(read.command_host == "127.0.0.1");
  CHECK(read.CommandText() == "command-tcp 127.0.0.1:1503");

  Endpoints serial;
  CHECK(serial.Parse("modbus-rtu /dev/pts/3"));
  CHECK_FALSE(serial.Complete());
  CHECK(serial.Parse("command-serial /dev/pts/4"));
  CHECK(serial.Parse("block-serial /dev/pts/5"));
  CHECK(serial.Complete());
  CHECK(serial.transport == Transport::kRtu);
  CHECK(serial.command_path == "/dev/pts/4");
  CHECK(serial.CommandText() == "command-serial /dev/pts/4");
  CHECK(serial.Lines() ==
        std::vector<std::string>{"modbus-rtu /dev/pts/3", "command-serial /dev/pts/4", "block-serial /dev/pts/5"});

  Endpoints bad;
  CHECK_FALSE(bad.Parse("command-tcp 127.0.0.1:0"));
  CHECK_FALSE(bad.Parse("command-tcp nocolon"));
  CHECK_FALSE(bad.Parse("listening on 1502"));
  CHECK_FALSE(bad.HasCommand());
}
