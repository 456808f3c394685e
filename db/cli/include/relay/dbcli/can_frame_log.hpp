#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace relay::dbcli {

// One line of relay-sim-drive's --frame-log: a frame as the simulated drives received it,
// stamped with the host's wall clock.
struct LoggedFrame {
  std::int64_t host_time_us = 0;
  std::uint32_t cob_id = 0;
  std::vector<std::uint8_t> data;
};

// Throws std::runtime_error naming the file and line when a line is malformed.
std::vector<LoggedFrame> read_can_frame_log(const std::filesystem::path& path);

// The moments a new wheel target went out: an RPDO1 (COB-ID 0x201..0x27F, controlword then the
// target velocity 0x60FF as int32, the mapping relay-lower configures) whose target differs
// from the one last sent to that node. Repeats of an unchanged target are not events.
std::vector<std::int64_t> target_change_times_us(const std::vector<LoggedFrame>& frames);

// For each command, the first target change at or after the moment its insert started:
// `starts_us` ascending. A change is used for one command only.
std::vector<std::optional<std::int64_t>> match_target_changes(
    const std::vector<std::int64_t>& starts_us, const std::vector<std::int64_t>& changes_us);

}  // namespace relay::dbcli
