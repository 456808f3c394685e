#include "relay/lower/drive_bus_output.hpp"

namespace relay::lower {

bool DriveBusOutput::set_motor_rpm(const std::array<double, 4>& motor_rpm) {
  return bus_.set_target_rpm(motor_rpm);
}

void DriveBusOutput::stop() {
  bus_.stop();
}

void DriveBusOutput::reset_faults(std::function<void(bool ok, std::string detail)> done) {
  bus_.fault_reset([done = std::move(done)](const std::vector<canopen::DriveFault>& failures) {
    done(failures.empty(), failures.empty() ? "drives re-enabled" : failures.front().description);
  });
}

std::string DriveBusOutput::status() const {
  if (bus_.fault_latched()) {
    const canopen::DriveFault& f = bus_.faults().back();
    return "drive " + std::to_string(f.node_id) + " " + std::string(to_string(f.kind)) + ": " +
           f.description;
  }
  if (!bus_.all_enabled()) return "drives not enabled";
  return "drives enabled";
}

}  // namespace relay::lower
