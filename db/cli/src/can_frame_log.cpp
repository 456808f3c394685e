#include "relay/dbcli/can_frame_log.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

namespace relay::dbcli {

namespace {

template <typename T>
bool parse_number(std::string_view text, T& value, int base = 10) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, base);
  return ec == std::errc() && end == text.data() + text.size();
}

std::optional<LoggedFrame> parse_line(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (fields.size() != 4) return std::nullopt;
  LoggedFrame frame;
  unsigned dlc = 0;
  if (!parse_number(fields[0], frame.host_time_us) || !parse_number(fields[1], frame.cob_id, 16) ||
      !parse_number(fields[2], dlc) || dlc > 8) {
    return std::nullopt;
  }
  if (fields[3] == "R") return frame;  // remote frame: a length, no data
  if (fields[3].size() != 2 * dlc) return std::nullopt;
  for (unsigned i = 0; i < dlc; ++i) {
    std::uint8_t byte = 0;
    if (!parse_number(fields[3].substr(2 * i, 2), byte, 16)) return std::nullopt;
    frame.data.push_back(byte);
  }
  return frame;
}

constexpr std::uint32_t kRpdo1Base = 0x200;

bool is_rpdo1(const LoggedFrame& f) {
  return f.cob_id > kRpdo1Base && f.cob_id <= kRpdo1Base + 0x7F && f.data.size() == 6;
}

// The target velocity (0x60FF, int32 little-endian) after the controlword.
std::int32_t target_of(const LoggedFrame& f) {
  return static_cast<std::int32_t>(
      static_cast<std::uint32_t>(f.data[2]) | static_cast<std::uint32_t>(f.data[3]) << 8 |
      static_cast<std::uint32_t>(f.data[4]) << 16 | static_cast<std::uint32_t>(f.data[5]) << 24);
}

}  // namespace

std::optional<std::int32_t> rpdo1_target(const LoggedFrame& frame) {
  if (!is_rpdo1(frame)) return std::nullopt;
  return target_of(frame);
}

std::vector<LoggedFrame> read_can_frame_log(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read frame log " + path.string());
  std::vector<LoggedFrame> frames;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 && line.starts_with("host_time_us")) continue;
    if (line.empty()) continue;
    auto frame = parse_line(line);
    if (!frame) {
      throw std::runtime_error(path.string() + ":" + std::to_string(number) +
                               ": not a frame log line: \"" + line + "\"");
    }
    frames.push_back(std::move(*frame));
  }
  return frames;
}

std::vector<TargetBurst> target_bursts(const std::vector<LoggedFrame>& frames) {
  std::map<std::uint32_t, std::int32_t> last_target;
  std::vector<TargetBurst> bursts;
  std::set<std::uint32_t> in_burst;
  for (const LoggedFrame& f : frames) {
    if (!is_rpdo1(f)) continue;
    const std::int32_t target = target_of(f);
    const auto it = last_target.find(f.cob_id);
    const bool changed = it == last_target.end() ? target != 0 : it->second != target;
    last_target[f.cob_id] = target;
    if (!changed || target == 0) continue;
    // Grouped by content, not by time: the frames of one command may be stamped late by a busy
    // adapter process, even after the next command was committed.
    if (bursts.empty() || in_burst.contains(f.cob_id)) {
      bursts.push_back({f.host_time_us, 0});
      in_burst.clear();
    }
    in_burst.insert(f.cob_id);
    ++bursts.back().frames;
  }
  return bursts;
}

StopOnBus stop_on_bus(const std::vector<LoggedFrame>& frames, std::int64_t after_us,
                      std::int64_t until_us) {
  std::set<std::uint32_t> drives;
  for (const LoggedFrame& f : frames) {
    if (is_rpdo1(f)) drives.insert(f.cob_id);
  }
  StopOnBus result;
  if (drives.empty()) return result;
  std::set<std::uint32_t> stopped;
  for (const LoggedFrame& f : frames) {
    if (!is_rpdo1(f) || f.host_time_us < after_us) continue;
    if (!result.all_zero_us) {
      if (target_of(f) == 0) stopped.insert(f.cob_id);
      if (stopped.size() == drives.size()) result.all_zero_us = f.host_time_us;
    } else if (f.host_time_us < until_us && target_of(f) != 0) {
      ++result.nonzero_after;
    }
  }
  return result;
}

}  // namespace relay::dbcli
