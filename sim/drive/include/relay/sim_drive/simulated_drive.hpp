#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/nmt.hpp"
#include "relay/canopen/pdo.hpp"

namespace relay::sim_drive {

using FrameSink = std::function<void(const can::CanFrame&)>;
using SimTime = std::chrono::steady_clock::time_point;

struct SimulatedDriveConfig {
  // Power-on value of 0x1017. Drives commonly ship with heartbeat off; the simulator defaults
  // to on so that a bus without a configuring master can still be seen.
  std::uint16_t heartbeat_ms = 100;
  // Power-on values of 0x6083 / 0x6084 / 0x6085, in velocity units (= rpm) per second.
  std::uint32_t profile_acceleration = 4000;
  std::uint32_t profile_deceleration = 4000;
  std::uint32_t quick_stop_deceleration = 20000;
};

// One CiA 402 servo drive in profile velocity mode as seen on the CAN bus: NMT slave with
// boot-up and heartbeat, an expedited SDO server for the objects the master uses, PDO mapping
// by the CiA 301 procedure (RPDO1 / TPDO1, power-on mapping = controlword / statusword only),
// the CiA 402 power state machine and a velocity ramp. Velocity units are rpm.
//
// Pure logic: time comes in as arguments, frames leave through the sink, so tests can drive
// it step by step; DriveSimulator supplies the clock on an io_context.
//
// Heartbeat consumer (0x1016, one entry): once configured and after the first heartbeat of
// the monitored producer, a silence longer than the entry's time is a heartbeat event: EMCY
// 0x8130 and, while the power stage is enabled (operation enabled or quick stop active), the
// reaction of a drive whose abort connection option (0x6007) is "fault": fault reaction active,
// braking at the quick-stop deceleration, then fault. The NMT state is left unchanged (0x1029
// "no state change"). In any other CiA 402 state only the EMCY is sent, and an EMCY 0x0000
// follows when the producer's heartbeat returns.
class SimulatedDrive {
 public:
  // Throws std::invalid_argument for a node id outside 1..127.
  SimulatedDrive(std::uint8_t node_id, FrameSink sink, SimulatedDriveConfig config = {});

  std::uint8_t node_id() const { return node_id_; }

  // Power on: boot-up message, then pre-operational.
  void power_on(SimTime now);
  // A frame seen on the bus (the drive ignores those not meant for it).
  void receive(const can::CanFrame& frame, SimTime now);
  // Advances the ramp and sends what is due (heartbeat, TPDO1 event timer).
  void tick(SimTime now);

  // ---- Injected faults ----
  // The drive detects an internal error: EMCY with this code, fault reaction, fault.
  void inject_emcy(std::uint16_t error_code, SimTime now);
  // Silent: no frame leaves the drive and none is processed (cable cut). Lifting the silence
  // lets it carry on where it was, as a loose connector would.
  void set_silent(bool silent) { silent_ = silent; }
  // Every SDO access to index:subindex is answered with this abort code from now on.
  void inject_sdo_abort(std::uint16_t index, std::uint8_t subindex, std::uint32_t abort_code);
  void clear_sdo_aborts() { sdo_aborts_.clear(); }

  // ---- Observation (tests, world simulator) ----
  canopen::NmtState nmt_state() const { return nmt_state_; }
  canopen::Cia402State state() const { return state_; }
  std::uint16_t statusword() const;
  std::uint16_t controlword() const { return controlword_; }
  double actual_rpm() const { return actual_velocity_; }
  std::int32_t target_velocity() const { return target_velocity_; }
  std::int8_t mode_of_operation() const { return mode_; }
  std::uint16_t heartbeat_ms() const { return heartbeat_ms_; }
  // 0x1016:01 as last written (0 after power-on and reset communication).
  std::uint32_t consumer_heartbeat_entry() const { return consumer_heartbeat_; }
  // Heartbeat events (consumer timeouts) since power-on.
  unsigned heartbeat_events() const { return heartbeat_events_; }
  bool silent() const { return silent_; }
  // The mapping in effect (the first "number of entries" entries of 0x1600 / 0x1A00).
  std::vector<canopen::PdoMappingEntry> rpdo1_mapping() const;
  std::vector<canopen::PdoMappingEntry> tpdo1_mapping() const;
  bool rpdo1_valid() const;
  bool tpdo1_valid() const;

 private:
  struct Access {
    std::uint32_t value = 0;
    std::uint8_t size_bytes = 0;
    std::uint32_t abort_code = 0;  // non-zero: refuse
  };
  void reset_communication();
  void reset_application();
  void emit(const can::CanFrame& frame);
  void send_boot_up(SimTime now);
  void send_heartbeat(SimTime now);
  void send_tpdo1(SimTime now);
  void handle_nmt(const canopen::NmtMessage& message, SimTime now);
  void handle_sdo(const can::CanFrame& frame, SimTime now);
  void handle_rpdo1(const can::CanFrame& frame, SimTime now);
  Access read_object(std::uint16_t index, std::uint8_t subindex) const;
  std::uint32_t write_object(std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                             std::uint8_t size_bytes, bool size_indicated, SimTime now);
  void apply_controlword(std::uint16_t controlword, SimTime now);
  void set_state(canopen::Cia402State state, SimTime now);
  void set_nmt_state(canopen::NmtState state, SimTime now);
  void after_change(SimTime now);
  void enter_fault(std::uint16_t error_code, SimTime now);
  void on_consumed_heartbeat(SimTime now);
  void on_heartbeat_event(SimTime now);

  std::uint8_t node_id_;
  FrameSink sink_;
  SimulatedDriveConfig config_;

  canopen::NmtState nmt_state_ = canopen::NmtState::kBootUp;
  bool powered_ = false;
  bool silent_ = false;

  // Communication area (reset by NMT reset communication).
  std::uint16_t heartbeat_ms_ = 0;
  std::uint32_t rpdo_cob_ = 0;
  std::uint8_t rpdo_type_ = 255;
  std::uint8_t rpdo_map_count_ = 0;
  std::array<std::uint32_t, 8> rpdo_entries_{};
  std::uint32_t tpdo_cob_ = 0;
  std::uint8_t tpdo_type_ = 255;
  std::uint16_t tpdo_inhibit_100us_ = 0;
  std::uint16_t tpdo_event_timer_ms_ = 0;
  std::uint8_t tpdo_map_count_ = 0;
  std::array<std::uint32_t, 8> tpdo_entries_{};
  std::uint32_t consumer_heartbeat_ = 0;
  std::optional<SimTime> consumer_last_seen_;  // monitoring runs once the first one arrived
  bool consumer_error_ = false;                // a heartbeat event not yet cleared

  // Application area (reset by NMT reset node).
  canopen::Cia402State state_ = canopen::Cia402State::kNotReadyToSwitchOn;
  std::uint16_t controlword_ = 0;
  std::int8_t mode_ = 0;
  std::int32_t target_velocity_ = 0;
  double actual_velocity_ = 0.0;
  std::uint32_t profile_acceleration_ = 0;
  std::uint32_t profile_deceleration_ = 0;
  std::uint32_t quick_stop_deceleration_ = 0;
  std::uint16_t error_code_ = 0;
  std::uint8_t error_register_ = 0;

  std::map<std::pair<std::uint16_t, std::uint8_t>, std::uint32_t> sdo_aborts_;

  std::optional<SimTime> last_tick_;
  SimTime last_heartbeat_{};
  SimTime last_tpdo_{};
  std::optional<std::uint16_t> last_sent_statusword_;
  unsigned sync_count_ = 0;
  unsigned heartbeat_events_ = 0;
};

}  // namespace relay::sim_drive
