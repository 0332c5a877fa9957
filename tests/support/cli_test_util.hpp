#pragma once
// Helpers for tests that run the real `standcal` binary through the shell
// (redirections in `args`) and read the files it wrote.
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace cli_test {

// Exit code of `standcal ARGS` (-1 if it did not exit normally).
inline int RunStandcal(const std::string& args) {
  const int status = std::system((std::string(STANDCAL_BINARY) + " " + args).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace cli_test
