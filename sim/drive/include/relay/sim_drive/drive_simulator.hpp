#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "relay/can/can_transport.hpp"
#include "relay/sim_drive/simulated_drive.hpp"

namespace relay::sim_drive {

struct DriveSimulatorConfig {
  std::vector<std::uint8_t> node_ids{1, 2, 3, 4};
  SimulatedDriveConfig drive;
  std::chrono::milliseconds tick_period{5};  // ramp integration and heartbeat/TPDO resolution
};

// Several simulated drives sharing one CAN bus, clocked by a timer on the io_context.
// Frames in: receive() (or attach() to a transport); frames out: the output sink.
class DriveSimulator {
 public:
  // Throws std::invalid_argument for an empty, duplicate or invalid node id list.
  DriveSimulator(boost::asio::io_context& io, DriveSimulatorConfig config = {});
  ~DriveSimulator();
  DriveSimulator(const DriveSimulator&) = delete;
  DriveSimulator& operator=(const DriveSimulator&) = delete;

  // Where the drives' frames go (a transport, the SLCAN adapter emulation, a test).
  void set_output(FrameSink sink) { output_ = std::move(sink); }
  // Sees every frame receive() is given, before the drives act on it: the bus as a witness
  // (relay-sim-drive --frame-log).
  void set_receive_tap(FrameSink tap) { receive_tap_ = std::move(tap); }
  // Opens the transport, feeds its frames to the drives and sends theirs through it.
  void attach(can::CanTransport& transport);

  // Powers the drives on (boot-up messages) and starts the clock.
  void start();
  void stop();
  void receive(const can::CanFrame& frame);

  // Fault injection, now or after a delay from the call.
  void inject_emcy(std::uint8_t node_id, std::uint16_t error_code,
                   std::chrono::milliseconds delay = {});
  void set_silent(std::uint8_t node_id, bool silent, std::chrono::milliseconds delay = {});
  void inject_sdo_abort(std::uint8_t node_id, std::uint16_t index, std::uint8_t subindex,
                        std::uint32_t abort_code);

  // Throws std::out_of_range for a node that is not simulated.
  SimulatedDrive& drive(std::uint8_t node_id);
  const SimulatedDrive& drive(std::uint8_t node_id) const;
  const std::vector<std::uint8_t>& node_ids() const { return config_.node_ids; }
  // Actual motor speed of every drive in node_ids order, for a world simulator.
  std::vector<double> actual_rpm() const;

 private:
  void schedule_tick();
  void after(std::chrono::milliseconds delay, std::function<void()> action);

  boost::asio::io_context& io_;
  DriveSimulatorConfig config_;
  std::vector<std::unique_ptr<SimulatedDrive>> drives_;
  FrameSink output_;
  FrameSink receive_tap_;
  boost::asio::steady_timer tick_timer_;
  std::vector<std::unique_ptr<boost::asio::steady_timer>> delayed_;
  bool running_ = false;
  std::shared_ptr<int> alive_;
};

}  // namespace relay::sim_drive
