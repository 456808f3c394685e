#include "relay/sim_drive/drive_simulator.hpp"

#include <spdlog/spdlog.h>

#include <set>
#include <stdexcept>
#include <string>

#include "relay/canopen/cob_id.hpp"

namespace relay::sim_drive {

DriveSimulator::DriveSimulator(boost::asio::io_context& io, DriveSimulatorConfig config)
    : io_(io), config_(std::move(config)), tick_timer_(io), alive_(std::make_shared<int>(0)) {
  if (config_.node_ids.empty()) throw std::invalid_argument("DriveSimulator: no nodes");
  if (config_.tick_period.count() <= 0) {
    throw std::invalid_argument("DriveSimulator: tick period must be > 0 ms");
  }
  std::set<std::uint8_t> seen;
  for (std::uint8_t node : config_.node_ids) {
    if (!seen.insert(node).second) {
      throw std::invalid_argument("DriveSimulator: node " + std::to_string(node) +
                                  " appears twice");
    }
    // Every drive transmits onto the same bus: the shared output sink.
    drives_.push_back(std::make_unique<SimulatedDrive>(
        node,
        [this](const can::CanFrame& frame) {
          if (output_) output_(frame);
        },
        config_.drive));
  }
}

DriveSimulator::~DriveSimulator() {
  alive_.reset();
  tick_timer_.cancel();
  for (auto& timer : delayed_) timer->cancel();
}

void DriveSimulator::attach(can::CanTransport& transport) {
  transport.open([this](const can::CanFrame& frame) { receive(frame); },
                 [&transport](const std::error_code& error, std::string_view what) {
                   spdlog::error("{}: {} ({})", transport.name(), what, error.message());
                 });
  set_output([&transport](const can::CanFrame& frame) { transport.send(frame); });
}

void DriveSimulator::start() {
  if (running_) return;
  running_ = true;
  const auto now = std::chrono::steady_clock::now();
  for (auto& drive : drives_) drive->power_on(now);
  schedule_tick();
}

void DriveSimulator::stop() {
  running_ = false;
  tick_timer_.cancel();
}

void DriveSimulator::schedule_tick() {
  tick_timer_.expires_after(config_.tick_period);
  tick_timer_.async_wait(
      [this, alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec) {
        if (ec || alive.expired() || !running_) return;
        const auto now = std::chrono::steady_clock::now();
        for (auto& drive : drives_) drive->tick(now);
        schedule_tick();
      });
}

void DriveSimulator::receive(const can::CanFrame& frame) {
  if (receive_tap_) receive_tap_(frame);
  const auto now = std::chrono::steady_clock::now();
  for (auto& drive : drives_) drive->receive(frame, now);
}

SimulatedDrive& DriveSimulator::drive(std::uint8_t node_id) {
  for (auto& drive : drives_) {
    if (drive->node_id() == node_id) return *drive;
  }
  throw std::out_of_range("DriveSimulator: node " + std::to_string(node_id) + " is not simulated");
}

const SimulatedDrive& DriveSimulator::drive(std::uint8_t node_id) const {
  return const_cast<DriveSimulator*>(this)->drive(node_id);
}

std::vector<double> DriveSimulator::actual_rpm() const {
  std::vector<double> rpm;
  for (const auto& drive : drives_) rpm.push_back(drive->actual_rpm());
  return rpm;
}

void DriveSimulator::after(std::chrono::milliseconds delay, std::function<void()> action) {
  if (delay.count() <= 0) {
    action();
    return;
  }
  auto timer = std::make_unique<boost::asio::steady_timer>(io_, delay);
  timer->async_wait([action = std::move(action),
                     alive = std::weak_ptr<int>(alive_)](const boost::system::error_code& ec) {
    if (!ec && !alive.expired()) action();
  });
  delayed_.push_back(std::move(timer));
}

void DriveSimulator::inject_emcy(std::uint8_t node_id, std::uint16_t error_code,
                                 std::chrono::milliseconds delay) {
  SimulatedDrive& target = drive(node_id);  // validates now, not when the timer fires
  after(delay, [&target, error_code] {
    target.inject_emcy(error_code, std::chrono::steady_clock::now());
  });
}

void DriveSimulator::set_silent(std::uint8_t node_id, bool silent,
                                std::chrono::milliseconds delay) {
  SimulatedDrive& target = drive(node_id);
  after(delay, [&target, silent, node_id] {
    spdlog::info("sim node {}: {}", node_id, silent ? "silent" : "talking again");
    target.set_silent(silent);
  });
}

void DriveSimulator::inject_sdo_abort(std::uint8_t node_id, std::uint16_t index,
                                      std::uint8_t subindex, std::uint32_t abort_code) {
  drive(node_id).inject_sdo_abort(index, subindex, abort_code);
}

}  // namespace relay::sim_drive
