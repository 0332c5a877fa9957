// One process per serial port (drivers/src/port_lock.hpp, docs/protocols.md
// §3): a transport's open takes the port exclusively — flock on the device
// node, then TIOCEXCL — so a second open is refused at once, naming the
// process that holds it; the lock goes with the holder however it ends.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <string>

#include "standcal/drivers/serial_block.hpp"
#include "standcal/drivers/serial_transport.hpp"
#include "test_skip.hpp"

using namespace standcal;
using namespace standcal::drivers;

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
  ~Pty() { ::close(master); }
};

// A child process that runs `body`, then waits (holding whatever it opened)
// until the parent writes a byte or kills it. Ready() returns once the body ran.
class Child {
 public:
  template <typename F>
  explicit Child(F body) {
    int ready[2], go[2];
    REQUIRE(::pipe(ready) == 0);
    REQUIRE(::pipe(go) == 0);
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      ::close(ready[0]);
      ::close(go[1]);
      const char result = body();
      (void)!::write(ready[1], &result, 1);
      char c;
      (void)!::read(go[0], &c, 1);
      ::_exit(0);
    }
    ::close(ready[1]);
    ::close(go[0]);
    ready_ = ready[0];
    go_ = go[1];
  }
  ~Child() {
    if (pid_ > 0) Kill();
    ::close(ready_);
    ::close(go_);
  }
  // The body's one-byte result, once it ran.
  char Ready() const {
    char c = 0;
    REQUIRE(::read(ready_, &c, 1) == 1);
    return c;
  }
  void Kill() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  void Finish() {
    (void)!::write(go_, "x", 1);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int ready_ = -1, go_ = -1;
};

// Runs as the unprivileged user nobody (TIOCEXCL does not hold against root).
bool BecomeNobody() { return ::setgid(65534) == 0 && ::setuid(65534) == 0; }

}  // namespace

TEST_CASE("a second open of a serial port in this process is refused, naming this process", "[serial][lock]") {
  Pty pty;
  TermiosTransport first({pty.slave});
  REQUIRE(first.Open().ok());
  TermiosTransport second({pty.slave});
  const Status refused = second.Open();
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().code == Error::Code::kInvalidArgument);  // refused, not a link to retry
  CHECK_THAT(refused.error().message, Catch::Contains("serial port " + pty.slave + " is in use by process " +
                                                      std::to_string(::getpid()) + " (test_drivers"));
  CHECK_FALSE(second.IsOpen());
  // Two readers of one port would each see half of its frames: a block too.
  BlockOptions o;
  o.serial.device = pty.slave;
  o.transport = TransportKind::kTermios;
  SerialBlock block(o);
  CHECK_THAT(block.Open().error().message, Catch::Contains("is in use by process"));
  first.Close();
  REQUIRE(second.Open().ok());
  CHECK(block.Open().error().message.find("in use") != std::string::npos);
}

TEST_CASE("another process holding the port: refused at once naming its PID, free again when it is killed",
          "[serial][lock]") {
  Pty pty;
  Child holder([&] {
    // Open for the child's life (it waits in Child until told or killed).
    auto* t = new TermiosTransport({pty.slave});
    return t->Open().ok() ? 'y' : 'n';
  });
  REQUIRE(holder.Ready() == 'y');
  TermiosTransport mine({pty.slave});
  const auto t0 = std::chrono::steady_clock::now();
  const Status refused = mine.Open();
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(500));
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error().message,
             Catch::Contains("is in use by process " + std::to_string(holder.pid()) + " (test_drivers"));
  // SIGKILL: no chance to clean up; the kernel releases the lock with its files.
  holder.Kill();
  REQUIRE(mine.Open().ok());
}

TEST_CASE("TIOCEXCL is set while open and cleared on close, even though the pty's other end stays open",
          "[serial][lock]") {
  if (::geteuid() != 0)
    standcal::testing::SkipTest("needs root to run an unprivileged child (TIOCEXCL binds non-root)");
  Pty pty;
  REQUIRE(::chmod(pty.slave.c_str(), 0666) == 0);
  auto nobody_opens = [&] {
    Child c([&] {
      if (!BecomeNobody()) return 'x';
      const int fd = ::open(pty.slave.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
      if (fd >= 0) return 'y';
      return errno == EBUSY ? 'b' : 'e';
    });
    return c.Ready();
  };
  REQUIRE(nobody_opens() == 'y');
  {
    TermiosTransport t({pty.slave});
    REQUIRE(t.Open().ok());
    CHECK(nobody_opens() == 'b');  // refused by the kernel before any lock is looked at
    // And what a standcal process (as nobody) is told: who holds it.
    Child c([&] {
      if (!BecomeNobody()) return 'x';
      TermiosTransport other({pty.slave});
      const Status s = other.Open();
      const std::string want = "is in use by process " + std::to_string(::getppid());
      return !s.ok() && s.error().message.find(want) != std::string::npos ? 'y' : 'n';
    });
    CHECK(c.Ready() == 'y');
  }
  CHECK(nobody_opens() == 'y');  // cleared by Close: the master (our Pty) kept the tty alive
}

TEST_CASE("a port left exclusive by a program that takes no lock is refused with the reason", "[serial][lock]") {
  if (::geteuid() != 0)
    standcal::testing::SkipTest("needs root to run an unprivileged child (TIOCEXCL binds non-root)");
  Pty pty;
  REQUIRE(::chmod(pty.slave.c_str(), 0666) == 0);
  const int fd = ::open(pty.slave.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  REQUIRE(fd >= 0);
  REQUIRE(::ioctl(fd, TIOCEXCL) == 0);
  Child c([&] {
    if (!BecomeNobody()) return 'x';
    TermiosTransport t({pty.slave});
    const Status s = t.Open();
    return !s.ok() && s.error().message.find("opened exclusively (TIOCEXCL) by a program that holds no lock") !=
                          std::string::npos
               ? 'y'
               : 'n';
  });
  CHECK(c.Ready() == 'y');
  ::ioctl(fd, TIOCNXCL);
  ::close(fd);
}
