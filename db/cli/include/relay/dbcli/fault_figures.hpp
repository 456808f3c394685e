#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "relay/dbcli/can_frame_log.hpp"

namespace relay::dbcli {

// relay-lower's CANopen master heartbeat (0x700 + node 127), which the drives supervise.
inline constexpr std::uint32_t kMasterHeartbeatCobId = 0x77F;

// When every drive's wheel target was zero at or after `after_us`: the latest RPDO1 target of
// each node the log knows, followed from `after_us` on. `at_after_us` tells whether any wheel
// was still turning at `after_us` (if not, the answer is `after_us` itself). Empty when some
// wheel still had a nonzero target at the end of the log.
struct WheelsZero {
  bool moving_at_after = false;
  std::optional<std::int64_t> all_zero_us;
};
WheelsZero wheels_zero_after(const std::vector<LoggedFrame>& frames, std::int64_t after_us);

// The longest silence between consecutive frames with `cob_id` that overlaps [from_us, to_us]
// (a silence running into or out of the window counts). Empty with fewer than two frames.
std::optional<std::int64_t> max_gap_us(const std::vector<LoggedFrame>& frames, std::uint32_t cob_id,
                                       std::int64_t from_us, std::int64_t to_us);

// How many times each seq was executed according to relay-lower's debug log lines
// ("seq N executed: ..."), across every log given (a restart's logs included).
std::map<std::int64_t, int> executions_in_logs(const std::vector<std::string>& log_texts);

}  // namespace relay::dbcli
