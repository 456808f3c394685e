#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace relay::test {

// What a command-line tool answered: its exit status and what it wrote.
struct Outcome {
  int exit_code = -1;  // -1 when it did not exit normally (a signal)
  std::string out;
  std::string err;
};

inline std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `command` through the shell with stdout and stderr captured in files under `scratch`
// (they may be large, and a pipe would need a reader thread).
inline Outcome run_shell(const std::string& command, const std::filesystem::path& scratch) {
  const auto out = scratch / "stdout";
  const auto err = scratch / "stderr";
  const std::string redirected = command + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(redirected.c_str());
  Outcome o;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.out = slurp(out);
  o.err = slurp(err);
  return o;
}

}  // namespace relay::test
