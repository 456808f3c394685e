#pragma once

#include <stdlib.h>

#include <bit>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

#include "relay/command.hpp"

namespace relay::signing::test {

// A NaN with the given bits; the robot may read any of these for a NULL column.
inline double nan_with_bits(std::uint64_t bits) {
  const double d = std::bit_cast<double>(bits);
  if (!(d != d)) throw std::logic_error("not a NaN pattern");
  return d;
}

// A twist command with every field set to something other than its default, so that each
// field's change is visible.
inline Command sample_twist_command() {
  Command c;
  c.robot_id = 3;
  c.seq = 41;
  c.issued_at = TimePoint(std::chrono::microseconds(1'700'000'000'123'456));
  c.expires_at = c.issued_at + std::chrono::milliseconds(500);
  c.kind = "twist";
  c.mode_text = "";
  c.speed_mps = 0.25;
  c.twist = {0.2, -0.1, 0.3};
  c.rule = "avoid_front";
  return c;
}

// A mode command in the form the database holds it: NaN twist.
inline Command sample_mode_command() {
  Command c = sample_twist_command();
  c.kind = "mode";
  c.mode_text = "forward";
  c.speed_mps = 0.4;
  c.rule = "cruise";
  return as_stored(c);
}

// A fresh directory under the system temp directory, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "signing-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace relay::signing::test
