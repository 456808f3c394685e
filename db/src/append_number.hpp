#pragma once

#include <array>
#include <charconv>
#include <cstdint>
#include <string>

// Numbers as COPY text and array text carry them, appended without a temporary string; private
// to relay::db.
namespace relay::db {

inline void append_number(std::string& out, std::int64_t value) {
  std::array<char, 24> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  out.append(buf.data(), end);
}

// The shortest digits that read back as the same double (what float8out writes, too).
inline void append_number(std::string& out, double value) {
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  out.append(buf.data(), end);
}

}  // namespace relay::db
