#include "relay/dbcli/can_frame_log.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <map>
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

}  // namespace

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

std::vector<std::int64_t> target_change_times_us(const std::vector<LoggedFrame>& frames) {
  std::map<std::uint32_t, std::int32_t> last_target;
  std::vector<std::int64_t> changes;
  for (const LoggedFrame& f : frames) {
    if (f.cob_id <= kRpdo1Base || f.cob_id > kRpdo1Base + 0x7F || f.data.size() != 6) continue;
    const auto target = static_cast<std::int32_t>(
        static_cast<std::uint32_t>(f.data[2]) | static_cast<std::uint32_t>(f.data[3]) << 8 |
        static_cast<std::uint32_t>(f.data[4]) << 16 | static_cast<std::uint32_t>(f.data[5]) << 24);
    // Each command changes the targets of all its wheels in one burst of frames; its first
    // frame is the one that left relay-lower first.
    const auto it = last_target.find(f.cob_id);
    const bool changed = it == last_target.end() ? target != 0 : it->second != target;
    last_target[f.cob_id] = target;
    if (changed && (changes.empty() || changes.back() != f.host_time_us)) {
      changes.push_back(f.host_time_us);
    }
  }
  return changes;
}

std::vector<std::optional<std::int64_t>> match_target_changes(
    const std::vector<std::int64_t>& starts_us, const std::vector<std::int64_t>& changes_us) {
  std::vector<std::optional<std::int64_t>> matched;
  auto next = changes_us.begin();
  for (std::size_t i = 0; i < starts_us.size(); ++i) {
    next = std::lower_bound(next, changes_us.end(), starts_us[i]);
    // Frames of one command come in a burst: the rest of the burst is not the next command's,
    // which cannot have been sent before that command's insert started.
    if (next == changes_us.end() || (i + 1 < starts_us.size() && *next >= starts_us[i + 1])) {
      matched.push_back(std::nullopt);
      continue;
    }
    matched.push_back(*next);
    ++next;
  }
  return matched;
}

}  // namespace relay::dbcli
