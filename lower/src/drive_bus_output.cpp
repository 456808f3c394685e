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
    // The first fault since the last reset is the cause; later ones are often its effects
    // (drives that time out once the bus is gone).
    const canopen::DriveFault& f = bus_.faults().front();
    const std::string source =
        f.node_id == 0 ? std::string("CAN bus") : "drive " + std::to_string(f.node_id);
    return source + " " + std::string(to_string(f.kind)) + ": " + f.description;
  }
  if (!bus_.all_enabled()) return "drives not enabled";
  return "drives enabled";
}

}  // namespace relay::lower
