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

// The wheel target an RPDO1 (COB-ID 0x201..0x27F, six bytes) carries; empty for other frames.
std::optional<std::int32_t> rpdo1_target(const LoggedFrame& frame);

// One new set of wheel targets on the bus: the RPDO1s (COB-ID 0x201..0x27F, controlword then
// the target velocity 0x60FF as int32, the mapping relay-lower configures) whose nonzero target
// differs from the one last sent to that node, grouped so that each node appears once per
// burst. A command that changes every wheel is one burst; repeats of an unchanged target and
// stops (zero targets: leases running out, shutdown) are no part of any.
struct TargetBurst {
  std::int64_t first_us = 0;  // when its first frame arrived
  std::size_t frames = 0;
};
std::vector<TargetBurst> target_bursts(const std::vector<LoggedFrame>& frames);

// What the bus saw of a stop committed at `after_us`: the moment by which every drive that the
// log shows receiving targets at all had received a zero target at or after `after_us` (empty
// when one never did), and how many RPDO1s with a nonzero target arrived after that moment and
// before `until_us` (a stop overridden by an older command would show here).
struct StopOnBus {
  std::optional<std::int64_t> all_zero_us;
  std::size_t nonzero_after = 0;
};
StopOnBus stop_on_bus(const std::vector<LoggedFrame>& frames, std::int64_t after_us,
                      std::int64_t until_us);

}  // namespace relay::dbcli
