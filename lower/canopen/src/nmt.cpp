#include "relay/canopen/nmt.hpp"

#include <stdexcept>
#include <string>

#include "frame_checks.hpp"
#include "relay/canopen/cob_id.hpp"

namespace relay::canopen {
std::string_view to_string(NmtCommand command) {
  switch (command) {
    case NmtCommand::kStart:
      return "start";
    case NmtCommand::kStop:
      return "stop";
    case NmtCommand::kEnterPreOperational:
      return "enter pre-operational";
    case NmtCommand::kResetNode:
      return "reset node";
    case NmtCommand::kResetCommunication:
      return "reset communication";
  }
  return "unknown NMT command";
}

std::string_view to_string(NmtState state) {
  switch (state) {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
  }
  return "unknown NMT state";
}

can::CanFrame make_nmt(NmtCommand command, std::uint8_t node_id) {
  detail::require_node(node_id, "make_nmt", /*allow_broadcast=*/true);
  can::CanFrame frame;
  frame.id = cob::kNmt;
  frame.dlc = 2;
  frame.data[0] = static_cast<std::uint8_t>(command);
  frame.data[1] = node_id;
  return frame;
}

FrameResult<NmtMessage> parse_nmt(const can::CanFrame& frame) {
  if (frame.extended) return Unexpected(FrameError::kExtendedId);
  if (frame.remote) return Unexpected(FrameError::kRemoteFrame);
  if (frame.id != cob::kNmt) return Unexpected(FrameError::kWrongCobId);
  if (frame.dlc != 2) return Unexpected(FrameError::kWrongLength);
  const std::uint8_t cs = frame.data[0];
  switch (static_cast<NmtCommand>(cs)) {
    case NmtCommand::kStart:
    case NmtCommand::kStop:
    case NmtCommand::kEnterPreOperational:
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication:
      if (frame.data[1] > kMaxNodeId) return Unexpected(FrameError::kNodeIdOutOfRange);
      return NmtMessage{static_cast<NmtCommand>(cs), frame.data[1]};
  }
  return Unexpected(FrameError::kBadCommand);
}

can::CanFrame make_sync() {
  can::CanFrame frame;
  frame.id = cob::kSync;
  frame.dlc = 0;
  return frame;
}

can::CanFrame make_heartbeat(std::uint8_t node_id, NmtState state) {
  detail::require_node(node_id, "make_heartbeat");
  can::CanFrame frame;
  frame.id = cob::kHeartbeat + node_id;
  frame.dlc = 1;
  frame.data[0] = static_cast<std::uint8_t>(state);
  return frame;
}

FrameResult<Heartbeat> parse_heartbeat(const can::CanFrame& frame) {
  const FrameResult<std::uint8_t> node = detail::node_of_data_frame(frame, cob::kHeartbeat, 1);
  if (!node) return Unexpected(node.error());
  const std::uint8_t raw = frame.data[0] & 0x7F;
  switch (static_cast<NmtState>(raw)) {
    case NmtState::kBootUp:
    case NmtState::kStopped:
    case NmtState::kOperational:
    case NmtState::kPreOperational:
      return Heartbeat{*node, static_cast<NmtState>(raw)};
  }
  return Unexpected(FrameError::kUnknownState);
}

}  // namespace relay::canopen
