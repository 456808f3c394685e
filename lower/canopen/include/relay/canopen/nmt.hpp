#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/frame_error.hpp"

namespace relay::canopen {

// NMT command specifiers (CiA 301, COB-ID 0x000, payload [cs, node]; node 0 = all nodes).
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// NMT state as carried by heartbeat messages (0x700 + node, one byte; bit 7 is the toggle of
// the old node-guarding protocol and is masked off).
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

std::string_view to_string(NmtCommand command);
std::string_view to_string(NmtState state);

struct NmtMessage {
  NmtCommand command = NmtCommand::kStart;
  std::uint8_t node_id = 0;  // 0 addresses every node
};

// Throws std::invalid_argument for a node id above 127.
can::CanFrame make_nmt(NmtCommand command, std::uint8_t node_id);
// An error for any other COB-ID, a dlc other than 2, an unknown command specifier or a node
// above 127.
FrameResult<NmtMessage> parse_nmt(const can::CanFrame& frame);

can::CanFrame make_sync();

struct Heartbeat {
  std::uint8_t node_id = 0;
  NmtState state = NmtState::kBootUp;
};

// Throws std::invalid_argument for an invalid node id.
can::CanFrame make_heartbeat(std::uint8_t node_id, NmtState state);
// An error unless COB-ID 0x701..0x77F, dlc 1 and a known state.
FrameResult<Heartbeat> parse_heartbeat(const can::CanFrame& frame);

// One entry (sub-index 1..127) of the consumer heartbeat time object 0x1016 (CiA 301): bits
// 24-31 reserved (0), bits 16-23 node id of the monitored producer, bits 0-15 timeout in ms.
// An entry with node id 0 (or above 127) or time 0 is unused. Sub-index 0 is the read-only
// count of entries the device supports. Monitoring starts with the first heartbeat received.
struct ConsumerHeartbeatEntry {
  std::uint8_t producer_node_id = 0;
  std::uint16_t timeout_ms = 0;

  constexpr bool in_use() const {
    return producer_node_id >= 1 && producer_node_id <= 127 && timeout_ms != 0;
  }
  constexpr std::uint32_t encode() const {
    return (static_cast<std::uint32_t>(producer_node_id) << 16) | timeout_ms;
  }
  // nullopt when the reserved bits 24-31 are set.
  static constexpr std::optional<ConsumerHeartbeatEntry> decode(std::uint32_t value) {
    if ((value & 0xFF000000u) != 0) return std::nullopt;
    return ConsumerHeartbeatEntry{static_cast<std::uint8_t>((value >> 16) & 0xFF),
                                  static_cast<std::uint16_t>(value & 0xFFFF)};
  }
  friend constexpr bool operator==(const ConsumerHeartbeatEntry&,
                                   const ConsumerHeartbeatEntry&) = default;
};

}  // namespace relay::canopen
