#pragma once

#include <string>

namespace relay::testing {

struct ProcessResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command and captures what it prints.
ProcessResult run_process(const std::string& command);

}  // namespace relay::testing
