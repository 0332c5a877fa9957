// One process per resource (common/include/standcal/common/file_lock.hpp):
// a second holder is refused at once, naming the first by PID, command line
// and what it drives; the lock goes with its holder however the holder ends.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "standcal/common/file_lock.hpp"
#include "temp_dir.hpp"

using namespace standcal;
namespace fs = std::filesystem;

namespace {
struct TempDir : standcal::testing::ScratchDir {
  TempDir() : ScratchDir("standcal-lock") {}
};
}  // namespace

TEST_CASE("file lock: a second holder in the same process is refused, naming the first", "[lock]") {
  TempDir d;
  const std::string path = (d.path / "lock").string();
  auto first = FileLock::Take(path, "data directory " + d.path.string(), "stand: modbus-tcp 127.0.0.1:1502");
  REQUIRE(first.ok());
  auto second = FileLock::Take(path, "data directory " + d.path.string());
  REQUIRE_FALSE(second.ok());
  CHECK(second.error().code == Error::Code::kBusy);
  const std::string& m = second.error().message;
  CHECK(m.find("data directory " + d.path.string() + " is in use by process " + std::to_string(::getpid())) !=
        std::string::npos);
  CHECK(m.find("stand: modbus-tcp 127.0.0.1:1502") != std::string::npos);
  CHECK(m.find("test_common") != std::string::npos);  // the holder's command line
  {
    FileLock moved = std::move(first).value();  // moving keeps the lock
    CHECK_FALSE(FileLock::Take(path, "x").ok());
  }
  // Released with its owner: the next one takes it.
  CHECK(FileLock::Take(path, "x").ok());
}

TEST_CASE("file lock: held by another process until that process is killed", "[lock]") {
  TempDir d;
  const std::string path = (d.path / "lock").string();
  int ready[2];
  REQUIRE(::pipe(ready) == 0);
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    auto held = FileLock::Take(path, "data directory", "stand: simulated");
    const char c = held.ok() ? 'y' : 'n';
    (void)!::write(ready[1], &c, 1);
    ::pause();  // until killed: the lock must go with the process
    ::_exit(0);
  }
  char c = 0;
  REQUIRE(::read(ready[0], &c, 1) == 1);
  REQUIRE(c == 'y');
  auto refused = FileLock::Take(path, "data directory");
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().code == Error::Code::kBusy);
  CHECK(refused.error().message.find("process " + std::to_string(child)) != std::string::npos);
  CHECK(refused.error().message.find("stand: simulated") != std::string::npos);
  CHECK(FlockHolder(path).find("process " + std::to_string(child)) == 0);
  REQUIRE(::kill(child, SIGKILL) == 0);
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  // SIGKILL left its words in the file; the lock is free all the same, and a
  // later refusal names the new holder, not the dead one.
  auto mine = FileLock::Take(path, "data directory", "stand: mine");
  REQUIRE(mine.ok());
  CHECK(FlockHolder(path).find("process " + std::to_string(::getpid())) == 0);
  auto again = FileLock::Take(path, "data directory");
  REQUIRE_FALSE(again.ok());
  CHECK(again.error().message.find("process " + std::to_string(::getpid())) != std::string::npos);
  CHECK(again.error().message.find("stand: mine") != std::string::npos);
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST_CASE("file lock: a lock that cannot be created is an error naming its path", "[lock]") {
  TempDir d;
  const std::string path = (d.path / "no-such-dir" / "lock").string();
  auto r = FileLock::Take(path, "data directory");
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == Error::Code::kIo);
  CHECK(r.error().message.find(path) != std::string::npos);
}
