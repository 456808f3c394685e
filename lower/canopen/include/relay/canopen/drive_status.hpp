#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "relay/canopen/cia402.hpp"
#include "relay/canopen/nmt.hpp"
#include "relay/canopen/service_time.hpp"

namespace relay::canopen {

// What our side is doing with a drive (not the drive's own state machine).
enum class DrivePhase : std::uint8_t {
  kIdle,        // nothing sent yet
  kBringingUp,  // configuration / enable sequence in progress
  kEnabled,     // operation enabled, targets are sent
  kFault,       // a fault was detected; targets are refused until fault_reset()
  kFailed,      // bring-up or fault reset failed; see the last fault
  kResetting,   // fault reset in progress
  kQuickStop,   // quick stop commanded; targets are refused until fault_reset()
};
std::string_view to_string(DrivePhase phase);

// Last TPDO1 of a drive.
struct DriveFeedback {
  std::uint16_t statusword = 0;
  std::optional<Cia402State> state;  // nullopt when the statusword is not a defined state
  double actual_rpm = 0.0;
  SteadyTime received_at{};
};

struct DriveFault {
  enum class Kind : std::uint8_t {
    kEmcy,              // emergency message with a non-zero error code
    kFaultState,        // statusword reports fault / fault reaction active
    kHeartbeatTimeout,  // the drive stopped producing heartbeats
    kBringUpFailed,     // an SDO abort, timeout or refused state transition
    kNmtState,          // the drive left NMT operational (boot-up, stopped, pre-op)
    kTransport,         // the CAN transport reported an error (node_id 0)
  };
  Kind kind = Kind::kEmcy;
  std::uint8_t node_id = 0;
  std::uint16_t error_code = 0;  // EMCY error code, 0x603F value, or 0
  std::uint32_t abort_code = 0;  // SDO abort code for kBringUpFailed, else 0
  std::string description;
  SteadyTime at{};
};
std::string_view to_string(DriveFault::Kind kind);

struct DriveStatus {
  std::uint8_t node_id = 0;
  DrivePhase phase = DrivePhase::kIdle;
  std::optional<NmtState> nmt_state;  // from the last heartbeat / boot-up
  std::optional<DriveFeedback> feedback;
  double target_rpm = 0.0;  // last commanded
};

}  // namespace relay::canopen
