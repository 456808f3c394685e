#pragma once

#include "relay/canopen/drive_bus.hpp"
#include "relay/lower/motion_output.hpp"

namespace relay::lower {

// MotionOutput over the CiA 402 drives of the platform.
class DriveBusOutput final : public MotionOutput {
 public:
  explicit DriveBusOutput(canopen::DriveBus& bus) : bus_(bus) {}

  bool set_motor_rpm(const std::array<double, 4>& motor_rpm) override;
  void stop() override;
  void reset_faults(std::function<void(bool ok, std::string detail)> done) override;
  std::string status() const override;

 private:
  canopen::DriveBus& bus_;
};

}  // namespace relay::lower
