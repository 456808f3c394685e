#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace relay::e2e {

// A wheel target as it reached the simulated drives: an RPDO1 (COB-ID 0x200 + node, controlword
// then the target velocity 0x60FF as int32, the mapping relay-lower configures) from
// relay-sim-drive's --frame-log, stamped with the host's wall clock when it arrived.
struct TargetFrame {
  std::int64_t host_time_us = 0;
  int node = 0;
  std::int32_t target = 0;
};

// Every RPDO1 in the frame log so far (other frames and a partly written last line skipped).
std::vector<TargetFrame> read_target_frames(const std::filesystem::path& frame_log);

// Frames with a nonzero target that arrived in [from_us, to_us].
std::int64_t count_nonzero_targets(const std::vector<TargetFrame>& frames, std::int64_t from_us,
                                   std::int64_t to_us);

}  // namespace relay::e2e
