#pragma once

#include <array>
#include <functional>
#include <string>

namespace relay::lower {

// Where accepted commands go: four motor speeds, in the motor order of the Mecanum table.
// The daemon never talks to CAN directly, so it can be tested against a recording fake and
// run on any drive layer.
class MotionOutput {
 public:
  virtual ~MotionOutput() = default;
  // False when the drives cannot take a target now (not enabled, fault latched); nothing moves.
  virtual bool set_motor_rpm(const std::array<double, 4>& motor_rpm) = 0;
  // Zero velocity on every wheel. Always safe to call.
  virtual void stop() = 0;
  // Clears latched faults and re-enables the drives; `done` reports the outcome on the loop.
  virtual void reset_faults(std::function<void(bool ok, std::string detail)> done) = 0;
  // One line for logs and ack reasons, e.g. "drive 2 fault: EMCY 0x2310 overcurrent".
  virtual std::string status() const = 0;
};

}  // namespace relay::lower
