// SerialBlock and the serial transports over a real pseudo-terminal pair: the
// test writes encoded frames into the master side, the driver reads the slave.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "standcal/drivers/block_frame.hpp"
#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/serial_transport.hpp"

using namespace standcal;
using namespace standcal::drivers;
using namespace std::chrono_literals;

namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    REQUIRE(master >= 0);
    REQUIRE(::grantpt(master) == 0);
    REQUIRE(::unlockpt(master) == 0);
    slave = ::ptsname(master);
  }
  ~Pty() { CloseMaster(); }
  void CloseMaster() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  void Write(const std::vector<uint8_t>& b) {
    size_t done = 0;
    while (done < b.size()) {
      ssize_t n = ::write(master, b.data() + done, b.size() - done);
      REQUIRE(n > 0);
      done += static_cast<size_t>(n);
    }
  }
};

std::vector<uint8_t> Frames(uint32_t first, uint32_t n) {
  std::vector<uint8_t> s;
  for (uint32_t c = first; c < first + n; ++c) {
    RawFrame f;
    f.counter = c;
    f.counts = {static_cast<int32_t>(c), -9810000, 2000000};
    f.temperature_centi_c = 2512;
    auto b = EncodeFrame(f);
    s.insert(s.end(), b.begin(), b.end());
  }
  return s;
}

BlockOptions Options(const std::string& device) {
  BlockOptions o;
  o.serial.device = device;
  o.transport = TransportKind::kTermios;
  return o;
}

// Polls until `want` samples arrived or the deadline passes.
Status PollUntil(SerialBlock& b, std::vector<BlockSample>& out, size_t want,
                 std::chrono::milliseconds deadline = 3000ms) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (out.size() < want && std::chrono::steady_clock::now() < end) {
    auto s = b.Poll(out, 50ms);
    if (!s.ok()) return s;
  }
  return OkStatus();
}

}  // namespace

TEST_CASE("termios transport reads what the other end writes, with timeout", "[serial]") {
  Pty pty;
  TermiosTransport t({pty.slave, 230400, 'E', 7, 2});
  REQUIRE(t.Open().ok());
  CHECK(t.OpenedPath() == pty.slave);
  CHECK_THAT(t.Describe(), Catch::Contains(pty.slave) && Catch::Contains("230400 7E2"));
  // The line discipline really got our framing.
  termios tio{};
  int fd = ::open(pty.slave.c_str(), O_RDWR | O_NOCTTY);
  REQUIRE(fd >= 0);
  REQUIRE(::tcgetattr(fd, &tio) == 0);
  ::close(fd);
  // (Linux ptys force CS8 and no parity, so only speed and stop bits are visible here.)
  CHECK(::cfgetospeed(&tio) == B230400);
  CHECK((tio.c_cflag & CSTOPB) != 0);
  CHECK((tio.c_iflag & (IXON | ICRNL)) == 0);
  CHECK((tio.c_lflag & ICANON) == 0);  // raw

  uint8_t buf[64];
  const auto t0 = std::chrono::steady_clock::now();
  auto r = t.Read(buf, sizeof buf, 100ms);
  const auto waited = std::chrono::steady_clock::now() - t0;
  REQUIRE(r.ok());
  CHECK(*r == 0);
  CHECK(waited >= 90ms);
  CHECK(waited < 1000ms);

  pty.Write({1, 2, 3, 0x0A, 0x0D, 0x03});  // no translation of CR/LF or ^C in raw mode
  std::vector<uint8_t> got;
  const auto end = std::chrono::steady_clock::now() + 2s;
  while (got.size() < 6 && std::chrono::steady_clock::now() < end) {
    auto n = t.Read(buf, sizeof buf, 100ms);
    REQUIRE(n.ok());
    got.insert(got.end(), buf, buf + *n);
  }
  CHECK(got == std::vector<uint8_t>{1, 2, 3, 0x0A, 0x0D, 0x03});

  const uint8_t out[] = {9, 8, 7};
  REQUIRE(t.Write(out, 3, 500ms).ok());
  uint8_t echo[3];
  pollfd p{pty.master, POLLIN, 0};
  REQUIRE(::poll(&p, 1, 2000) == 1);
  REQUIRE(::read(pty.master, echo, 3) == 3);
  CHECK(echo[0] == 9);
  CHECK(echo[2] == 7);
}

TEST_CASE("termios transport: errors are values", "[serial]") {
  TermiosTransport missing({"/dev/does-not-exist-standcal"});
  auto s = missing.Open();
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kNotConnected);
  CHECK_THAT(s.error().message, Catch::Contains("/dev/does-not-exist-standcal"));
  TermiosTransport not_tty({"/dev/null"});
  s = not_tty.Open();
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("not a terminal"));
  uint8_t b[4];
  auto r = missing.Read(b, 4, 10ms);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kNotConnected);
  TermiosTransport bad_baud({"/dev/null", 12345});
  CHECK_THAT(bad_baud.Open().error().message, Catch::Contains("12345"));
}

TEST_CASE("libserialport transport refuses a pty with a clear error, USB discovery errors are values", "[serial]") {
  Pty pty;
  LibSerialPortTransport t({pty.slave});
  auto s = t.Open();
  if (!s.ok()) {  // libserialport 0.1.1: cannot open ptys
    CHECK(s.error().code == Error::Code::kNotConnected);
    CHECK_THAT(s.error().message, Catch::Contains(pty.slave) && Catch::Contains("termios"));
    CHECK_FALSE(t.IsOpen());
  } else {
    // A newer libserialport may open it; then it must work like termios.
    pty.Write({0x42});
    uint8_t b;
    auto r = t.Read(&b, 1, 2000ms);
    REQUIRE(r.ok());
    CHECK(*r == 1);
  }
  auto m = ParseUsbMatch("usb:0403:6001:A5XK3RJT");
  REQUIRE(m.ok());
  CHECK(m->vid == 0x0403);
  CHECK(m->pid == 0x6001);
  CHECK(m->serial == "A5XK3RJT");
  CHECK(m->ToString() == "usb:0403:6001:A5XK3RJT");
  CHECK(ParseUsbMatch("usb:1a86:7523")->serial.empty());
  CHECK_FALSE(ParseUsbMatch("usb:12345:1").ok());
  CHECK_FALSE(ParseUsbMatch("usb:0403").ok());
  CHECK_FALSE(ParseUsbMatch("usb:0403:6001:").ok());
  // A device that is certainly not plugged in.
  auto found = FindUsbPort({0xfffe, 0xfffd, "NOPE"});
  REQUIRE_FALSE(found.ok());
  CHECK(found.error().code == Error::Code::kNotConnected);
  CHECK_THAT(found.error().message, Catch::Contains("usb:fffe:fffd:NOPE"));
  // SerialBlock with a usb: device fails to open the same way (auto -> libserialport).
  BlockOptions o;
  o.serial.device = "usb:fffe:fffd";
  SerialBlock block(o);
  CHECK_THAT(block.Describe(), Catch::Contains("libserialport"));
  auto bs = block.Open();
  REQUIRE_FALSE(bs.ok());
  CHECK_THAT(bs.error().message, Catch::Contains("usb:fffe:fffd"));
  CHECK(block.Stats().io_errors == 1);
}

TEST_CASE("SerialBlock: samples are scaled, stamped and counted", "[serial][block]") {
  Pty pty;
  auto opts = Options(pty.slave);
  opts.scale = 1e-6;
  SerialBlock block(opts);
  REQUIRE(block.Open().ok());
  const auto before = std::chrono::steady_clock::now();
  pty.Write(Frames(1000, 50));
  std::vector<BlockSample> out;
  REQUIRE(PollUntil(block, out, 50).ok());
  REQUIRE(out.size() == 50);
  CHECK(out[0].counter == 1000);
  CHECK(out[49].counter == 1049);
  CHECK(out[0].reading[0] == Approx(1000e-6));
  CHECK(out[0].reading[1] == Approx(-9.81));
  CHECK(out[0].reading[2] == Approx(2.0));
  CHECK(out[0].temperature_c == Approx(25.12));
  CHECK(out[0].time >= before);
  CHECK(out[49].time >= out[0].time);
  auto st = block.Stats();
  CHECK(st.frames_ok == 50);
  CHECK(st.garbage_bytes == 0);
  CHECK(st.samples_missing == 0);
}

TEST_CASE("SerialBlock: unit g and counts", "[serial][block]") {
  Pty pty;
  auto opts = Options(pty.slave);
  opts.unit = BlockUnit::kCounts;
  opts.scale = 1;
  SerialBlock block(opts);
  REQUIRE(block.Open().ok());
  pty.Write(Frames(5, 1));
  std::vector<BlockSample> out;
  REQUIRE(PollUntil(block, out, 1).ok());
  REQUIRE(out.size() == 1);
  CHECK(out[0].reading[1] == -9810000.0);
}

TEST_CASE("SerialBlock: garbage, corrupted and dropped frames are all counted", "[serial][block]") {
  Pty pty;
  SerialBlock block(Options(pty.slave));
  REQUIRE(block.Open().ok());
  std::vector<uint8_t> s = {0x01, 0x02, 0x03};  // 3 garbage bytes
  auto a = Frames(0, 10);
  s.insert(s.end(), a.begin(), a.end());
  auto bad = Frames(10, 1);
  bad[12] ^= 0xFF;  // corrupted: counted as bad CRC (and its 22 bytes as garbage)
  s.insert(s.end(), bad.begin(), bad.end());
  auto b = Frames(14, 6);  // 11..13 never sent: 3 more missing
  s.insert(s.end(), b.begin(), b.end());
  pty.Write(s);
  std::vector<BlockSample> out;
  REQUIRE(PollUntil(block, out, 16).ok());
  CHECK(out.size() == 16);
  auto st = block.Stats();
  CHECK(st.frames_ok == 16);
  CHECK(st.frames_bad_crc == 1);
  CHECK(st.garbage_bytes == 3 + 22);
  CHECK(st.samples_missing == 4);  // 10 (bad CRC) + 11, 12, 13 (dropped)
}

TEST_CASE("SerialBlock: Flush discards pending bytes without counting them missing", "[serial][block]") {
  Pty pty;
  SerialBlock block(Options(pty.slave));
  REQUIRE(block.Open().ok());
  pty.Write(Frames(0, 5));
  std::vector<BlockSample> out;
  REQUIRE(PollUntil(block, out, 5).ok());
  // Half a frame arrives, then a flush: the partial frame must not be glued to later bytes.
  auto next = Frames(5, 3);
  pty.Write(std::vector<uint8_t>(next.begin(), next.begin() + 11));
  // Wait until the bytes are readable on the slave side before flushing.
  int fd = ::open(pty.slave.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK);
  REQUIRE(fd >= 0);
  pollfd p{fd, POLLIN, 0};
  REQUIRE(::poll(&p, 1, 2000) == 1);
  ::close(fd);
  block.Flush();
  pty.Write(Frames(100, 3));
  out.clear();
  REQUIRE(PollUntil(block, out, 3).ok());
  REQUIRE(out.size() == 3);
  CHECK(out[0].counter == 100);
  CHECK(block.Stats().samples_missing == 0);
  CHECK(block.Stats().frames_bad_crc == 0);
}

TEST_CASE("SerialBlock: a vanished port is an error value, re-Open works and gaps are counted", "[serial][block]") {
  Pty pty;
  SerialBlock block(Options(pty.slave));
  std::vector<BlockSample> out;
  SECTION("not open yet") {
    auto s = block.Poll(out, 10ms);
    REQUIRE_FALSE(s.ok());
    CHECK(s.error().code == Error::Code::kNotConnected);
  }
  SECTION("close and re-open the same port") {
    REQUIRE(block.Open().ok());
    pty.Write(Frames(0, 3));
    REQUIRE(PollUntil(block, out, 3).ok());
    block.Close();
    CHECK_FALSE(block.Poll(out, 10ms).ok());
    REQUIRE(block.Open().ok());
    pty.Write(Frames(8, 2));  // 3..7 lost while closed
    REQUIRE(PollUntil(block, out, 5).ok());
    CHECK(out.back().counter == 9);
    auto st = block.Stats();
    CHECK(st.reconnects == 1);
    CHECK(st.samples_missing == 5);
  }
  SECTION("the other end goes away") {
    REQUIRE(block.Open().ok());
    pty.Write(Frames(0, 2));
    REQUIRE(PollUntil(block, out, 2).ok());
    pty.CloseMaster();  // like unplugging a USB adapter: the device node disappears
    Status s = OkStatus();
    const auto end = std::chrono::steady_clock::now() + 3s;
    while (s.ok() && std::chrono::steady_clock::now() < end) s = block.Poll(out, 50ms);
    REQUIRE_FALSE(s.ok());
    CHECK(s.error().code == Error::Code::kIo);
    CHECK_THAT(s.error().message, Catch::Contains(pty.slave));
    CHECK_FALSE(block.IsOpen());
    CHECK(block.Stats().io_errors == 1);
    CHECK_THAT(block.Stats().last_error, Catch::Contains(pty.slave));
    auto again = block.Poll(out, 10ms);
    CHECK(again.error().code == Error::Code::kNotConnected);
    CHECK_FALSE(block.Open().ok());  // node gone
  }
}
