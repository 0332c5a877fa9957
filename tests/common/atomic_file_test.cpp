// Whole-file replacement (common/include/standcal/common/atomic_file.hpp):
// after success the target holds exactly the new text; after any failure it
// holds exactly the old one (or does not exist), and no temporary file stays.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "standcal/common/atomic_file.hpp"
#include "temp_dir.hpp"

using namespace standcal;
namespace fs = std::filesystem;

namespace {

struct TempDir : standcal::testing::ScratchDir {
  TempDir() : ScratchDir("standcal-atomic") {}
};

std::string Slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Put(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  REQUIRE(out.good());
}

// Every name in `dir`, sorted: a temporary file left behind shows up here.
std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("atomic file: writes a new file and replaces an old one, leaving nothing else", "[atomic_file]") {
  TempDir d;
  const fs::path target = d.path / "report.yaml";
  REQUIRE(WriteFileAtomically(target, "first\n").ok());
  CHECK(Slurp(target) == "first\n");
  REQUIRE(WriteFileAtomically(target, std::string("a\0b", 3)).ok());
  CHECK(Slurp(target) == std::string("a\0b", 3));
  REQUIRE(WriteFileAtomically(target, "").ok());
  CHECK(fs::exists(target));
  CHECK(Slurp(target).empty());
  CHECK(Names(d.path) == std::vector<std::string>{"report.yaml"});
}

TEST_CASE("atomic file: a target whose directory does not exist is an error naming it, nothing is made",
          "[atomic_file]") {
  TempDir d;
  const fs::path target = d.path / "missing" / "plan.yaml";
  const Status s = WriteFileAtomically(target, "text\n");
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kIo);
  CHECK(Contains(s.error().message, (d.path / "missing" / "plan.yaml.tmp-").string()));
  CHECK(Contains(s.error().message, "cannot create: No such file or directory"));
  CHECK(Names(d.path).empty());
}

TEST_CASE("atomic file: a failed rename leaves the target as it was and removes the temporary file", "[atomic_file]") {
  TempDir d;
  // A non-empty directory cannot be replaced by a file: rename(2) fails
  // after everything before it succeeded.
  const fs::path target = d.path / "out.csv";
  fs::create_directory(target);
  Put(target / "kept", "old");
  const Status s = WriteFileAtomically(target, "new\n");
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().code == Error::Code::kIo);
  CHECK(Contains(s.error().message, target.string() + ": rename from out.csv.tmp-"));
  CHECK(fs::is_directory(target));
  CHECK(Slurp(target / "kept") == "old");
  CHECK(Names(d.path) == std::vector<std::string>{"out.csv"});
}

TEST_CASE("atomic file: streamed text larger than the buffer arrives whole and in order", "[atomic_file]") {
  TempDir d;
  const fs::path target = d.path / "out.csv";
  Put(target, "old\n");
  std::string expected;
  {
    Result<AtomicFile> file = AtomicFile::Create(target);
    REQUIRE(file.ok());
    CHECK(file->temp_path().parent_path() == d.path);
    for (int i = 0; i < 20000; ++i) {
      const std::string row = std::to_string(i) + ",0.125,-3.5e-07\n";
      REQUIRE(file->Write(row).ok());
      expected += row;
    }
    REQUIRE(file->Write(std::string(200000, 'x')).ok());  // one write larger than the buffer
    expected += std::string(200000, 'x');
    // Until the commit the reader sees the old file.
    CHECK(Slurp(target) == "old\n");
    REQUIRE(file->Commit().ok());
    CHECK_FALSE(file->Commit().ok());  // once only
  }
  CHECK(Slurp(target) == expected);
  CHECK(Names(d.path) == std::vector<std::string>{"out.csv"});
}

TEST_CASE("atomic file: abandoned without a commit, the temporary file goes and the target stays", "[atomic_file]") {
  TempDir d;
  const fs::path target = d.path / "calibration.yaml";
  Put(target, "old\n");
  {
    Result<AtomicFile> file = AtomicFile::Create(target);
    REQUIRE(file.ok());
    REQUIRE(file->Write(std::string(100000, 'n')).ok());  // reaches the temporary file
    CHECK(fs::exists(file->temp_path()));
    CHECK(Names(d.path).size() == 2);
    AtomicFile moved = std::move(file).value();  // the move hands the file over, once
    CHECK(Names(d.path).size() == 2);
  }
  CHECK(Slurp(target) == "old\n");
  CHECK(Names(d.path) == std::vector<std::string>{"calibration.yaml"});
}

TEST_CASE("atomic file: a write that fails (file size limit) leaves the target and no temporary file",
          "[atomic_file]") {
  TempDir d;
  const fs::path target = d.path / "plan.yaml";
  Put(target, "old\n");
  // The limit is the process's: set in a child, which reports by exit code
  // (0: failed as expected, naming the step and the reason).
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
    const rlimit limit{4096, 4096};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(2);
    const Status s = WriteFileAtomically(target, std::string(100000, 'y'));
    if (s.ok()) ::_exit(3);
    if (!Contains(s.error().message, ": write: File too large")) ::_exit(4);
    ::_exit(0);
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(Slurp(target) == "old\n");
  CHECK(Names(d.path) == std::vector<std::string>{"plan.yaml"});
}
