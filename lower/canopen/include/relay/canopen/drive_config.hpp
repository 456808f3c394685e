#pragma once

#include <chrono>
#include <cstdint>

namespace relay::canopen {

// Per-drive settings of the CiA 402 bring-up and supervision.
struct DriveConfig {
  // Velocity objects (0x60FF, 0x606C) are assumed to be in motor rpm. Drives that count in
  // other units (0.1 rpm, encoder increments per second, ...) set the factor here:
  // drive units = rpm * velocity_units_per_rpm; accelerations use units per second.
  double velocity_units_per_rpm = 1.0;
  double profile_acceleration_rpm_per_s = 4000.0;
  double profile_deceleration_rpm_per_s = 4000.0;
  // Our rpm are "wheel pushes the platform forward" (see relay::mecanum). A drive whose motor
  // is mounted mirrored (typically the right-hand side) turns the other way for the same
  // velocity value; invert_direction flips the sign of targets and feedback for it.
  bool invert_direction = false;

  std::uint16_t heartbeat_producer_ms = 100;  // written to 0x1017 on the drive
  // A drive whose heartbeat is silent this long is a fault. CiA 301 practice: comfortably
  // above the producer time so that one lost frame is not an emergency stop.
  std::chrono::milliseconds heartbeat_timeout{350};

  // The reverse direction: the drive consumes the master's heartbeat (0x1016:01) and takes
  // its communication-error reaction (EMCY 0x8130, fault, motor braked to standstill) when
  // the master falls silent this long, e.g. because relay-lower was killed. Node id 0 = not
  // configured (0x1016 is left untouched); DriveBus sets it to its master_node_id.
  std::uint8_t heartbeat_consumer_node_id = 0;
  std::uint16_t heartbeat_consumer_timeout_ms = 350;

  std::uint8_t tpdo1_transmission_type = 255;  // event driven
  std::uint16_t tpdo1_event_timer_ms = 100;    // periodic feedback even without a change; 0 = off

  // Reset communication first so the drive starts from its power-on communication
  // parameters and announces itself with a boot-up message.
  bool reset_communication = true;

  std::chrono::milliseconds sdo_timeout{200};
  int sdo_retries = 2;  // extra attempts after the first
  // Waiting for the boot-up message, the NMT state in a heartbeat or a statusword state.
  std::chrono::milliseconds state_timeout{1000};
  int state_retries = 2;
};

}  // namespace relay::canopen
