#pragma once
// Files that readers see whole or not at all: the one way standcal replaces a
// file (reports, plans, calibration files, the plan cache, the run
// directory's small files, `standcal apply --out`).
//
// The text goes to a temporary file beside the target (same directory, so
// rename(2) never crosses a file system and is atomic), which is fsync'ed,
// renamed over the target, and then the directory is fsync'ed so the new
// name survives a power loss too. A crash, a full disk or any failed step
// leaves the earlier file (if any) intact, never half a file, and no
// temporary file behind. Each temporary name is unique ("NAME.tmp-PID-N"):
// two writers of the same target (two processes caching the same plan) each
// write a whole file, and the last rename wins.
#include <filesystem>
#include <string>
#include <string_view>

#include "standcal/common/result.hpp"

namespace standcal {

// A file being written under a temporary name: Create, Write (any number of
// times: the text is buffered), Commit. Destroyed or moved-from without a
// successful Commit, the temporary file is removed and the target untouched.
// Every error (kIo) names the file and the failed step, with the system's
// reason ("…/report.yaml.tmp-4242-0: write: No space left on device"); after
// one, the temporary file is already removed and every later call fails.
class AtomicFile {
 public:
  // Creates the temporary file (mode 0666 less the umask, as fopen would).
  // The directory must exist.
  static Result<AtomicFile> Create(const std::filesystem::path& target);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  [[nodiscard]] Status Write(std::string_view text);
  // Writes what is buffered, fsyncs and closes the temporary file, renames it
  // over the target and fsyncs the directory. An error from the last step
  // (the directory's fsync) means the new file is in place but its name may
  // not survive a power loss; the message says so.
  [[nodiscard]] Status Commit();

  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& temp_path() const { return temp_; }

 private:
  AtomicFile(std::filesystem::path target, std::filesystem::path temp, int fd);
  Status WriteAll(std::string_view text);
  // Closes and removes the temporary file; the error of `step` on `file`.
  Error Abandon(const std::filesystem::path& file, const std::string& step, int error_number);
  void Discard();

  std::filesystem::path target_;
  std::filesystem::path temp_;
  int fd_ = -1;  // -1: committed, abandoned or moved from
  std::string buffer_;
};

// The whole file in one call: AtomicFile::Create, Write, Commit.
[[nodiscard]] Status WriteFileAtomically(const std::filesystem::path& target, std::string_view contents);

}  // namespace standcal
