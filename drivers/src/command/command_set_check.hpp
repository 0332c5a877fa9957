#pragma once
// The checks of a command-set description (command_set.cpp), with the key
// each problem belongs to, so the loader can name it (file and key).
#include <string>

#include "standcal/drivers/command_set.hpp"

namespace standcal::drivers {

struct CommandSetProblem {
  std::string key;   // relative to the description's top level, e.g. "operations.move[2].send"; "" for the whole
  std::string what;  // "" when there is no problem
};

CommandSetProblem CheckCommandSet(const CommandSet& set);

}  // namespace standcal::drivers
