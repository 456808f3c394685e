#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "relay/can/can_frame.hpp"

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
// nullopt for any other COB-ID, a dlc other than 2, or an unknown command specifier.
std::optional<NmtMessage> parse_nmt(const can::CanFrame& frame);

can::CanFrame make_sync();

struct Heartbeat {
  std::uint8_t node_id = 0;
  NmtState state = NmtState::kBootUp;
};

// Throws std::invalid_argument for an invalid node id.
can::CanFrame make_heartbeat(std::uint8_t node_id, NmtState state);
// nullopt unless COB-ID 0x701..0x77F, dlc 1 and a known state.
std::optional<Heartbeat> parse_heartbeat(const can::CanFrame& frame);

}  // namespace relay::canopen
