#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace relay::cli {

// One program started with posix_spawn, its stdout and stderr going to a log file, so a test or
// a benchmark can wait for a line it prints, stop it with SIGTERM like an init system would, and
// see its exit status. The destructor kills what is still running, so a failure leaves nothing.
class ChildProcess {
 public:
  // Throws std::runtime_error when the program cannot be started.
  ChildProcess(std::vector<std::string> argv, std::filesystem::path log_file);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();

  pid_t pid() const { return pid_; }
  const std::filesystem::path& log_file() const { return log_file_; }
  // Everything the program printed so far.
  std::string output() const;
  // True once `text` appears in the output; false after `limit` or when the program ended
  // without printing it.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds limit) const;

  bool running();
  // Exit code (128 + signal when a signal ended it); nullopt when still running after `limit`.
  std::optional<int> wait(std::chrono::milliseconds limit);
  // SIGTERM, then wait; SIGKILL when the program ignores it. Returns the exit code.
  int terminate(std::chrono::milliseconds grace = std::chrono::milliseconds(5000));

  // The command line, for failure messages.
  std::string command_line() const;

 private:
  bool reap(int options);

  std::vector<std::string> argv_;
  std::filesystem::path log_file_;
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
};

}  // namespace relay::cli
