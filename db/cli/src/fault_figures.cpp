#include "relay/dbcli/fault_figures.hpp"

#include <algorithm>
#include <charconv>
#include <sstream>

namespace relay::dbcli {

WheelsZero wheels_zero_after(const std::vector<LoggedFrame>& frames, std::int64_t after_us) {
  std::map<std::uint32_t, std::int32_t> latest;  // node's RPDO1 COB-ID -> its last target
  auto any_moving = [&latest] {
    return std::any_of(latest.begin(), latest.end(), [](const auto& kv) { return kv.second != 0; });
  };
  WheelsZero out;
  bool at_after_seen = false;
  for (const LoggedFrame& f : frames) {
    const std::optional<std::int32_t> target = rpdo1_target(f);
    if (!target) continue;
    if (!at_after_seen && f.host_time_us >= after_us) {
      at_after_seen = true;
      out.moving_at_after = any_moving();
      if (!out.moving_at_after) {
        out.all_zero_us = after_us;
        return out;
      }
    }
    latest[f.cob_id] = *target;
    if (at_after_seen && !any_moving()) {
      out.all_zero_us = f.host_time_us;
      return out;
    }
  }
  if (!at_after_seen) {
    out.moving_at_after = any_moving();
    if (!out.moving_at_after) out.all_zero_us = after_us;
  }
  return out;
}

std::optional<std::int64_t> max_gap_us(const std::vector<LoggedFrame>& frames, std::uint32_t cob_id,
                                       std::int64_t from_us, std::int64_t to_us) {
  std::optional<std::int64_t> previous;
  std::optional<std::int64_t> largest;
  for (const LoggedFrame& f : frames) {
    if (f.cob_id != cob_id) continue;
    if (previous && f.host_time_us > from_us && *previous < to_us) {
      largest = std::max(largest.value_or(0), f.host_time_us - *previous);
    }
    previous = f.host_time_us;
  }
  return largest;
}

std::map<std::int64_t, int> executions_in_logs(const std::vector<std::string>& log_texts) {
  static constexpr std::string_view kMarker = "seq ";
  static constexpr std::string_view kExecuted = " executed:";
  std::map<std::int64_t, int> out;
  for (const std::string& text : log_texts) {
    std::istringstream lines(text);
    std::string line;
    while (std::getline(lines, line)) {
      const auto end = line.find(kExecuted);
      if (end == std::string::npos) continue;
      const auto start = line.rfind(kMarker, end);
      if (start == std::string::npos) continue;
      std::int64_t seq = 0;
      const char* first = line.data() + start + kMarker.size();
      const char* last = line.data() + end;
      const auto [ptr, ec] = std::from_chars(first, last, seq);
      if (ec == std::errc() && ptr == last) ++out[seq];
    }
  }
  return out;
}

}  // namespace relay::dbcli
