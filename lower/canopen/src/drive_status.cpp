#include "relay/canopen/drive_status.hpp"

namespace relay::canopen {

std::string_view to_string(DrivePhase phase) {
  switch (phase) {
    case DrivePhase::kIdle:
      return "idle";
    case DrivePhase::kBringingUp:
      return "bringing up";
    case DrivePhase::kEnabled:
      return "enabled";
    case DrivePhase::kFault:
      return "fault";
    case DrivePhase::kFailed:
      return "failed";
    case DrivePhase::kResetting:
      return "resetting";
    case DrivePhase::kQuickStop:
      return "quick stop";
  }
  return "unknown phase";
}

std::string_view to_string(DriveFault::Kind kind) {
  switch (kind) {
    case DriveFault::Kind::kEmcy:
      return "emcy";
    case DriveFault::Kind::kFaultState:
      return "fault state";
    case DriveFault::Kind::kHeartbeatTimeout:
      return "heartbeat timeout";
    case DriveFault::Kind::kBringUpFailed:
      return "bring-up failed";
    case DriveFault::Kind::kNmtState:
      return "nmt state";
    case DriveFault::Kind::kTransport:
      return "transport";
  }
  return "unknown fault";
}

}  // namespace relay::canopen
