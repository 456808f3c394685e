#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstdint>
#include <memory>
#include <optional>

#include "relay/can/can_transport.hpp"
#include "relay/canopen/cia402_state_machine.hpp"
#include "relay/canopen/drive_config.hpp"
#include "relay/canopen/drive_status.hpp"

namespace relay::canopen {

// A Cia402StateMachine (see there for the bring-up and supervision) on an io_context: frames go
// out through `transport`, time is the steady clock, and one steady_timer wakes the machine at
// its earliest deadline (SDO timeout, state timeout, heartbeat loss). Single-threaded: every
// method and callback runs on the io_context thread. The owner feeds received frames in through
// handle_frame() (DriveBus does that for all its drives).
class Cia402Drive {
 public:
  using Completion = Cia402StateMachine::Completion;
  using FaultHandler = Cia402StateMachine::FaultHandler;
  using FeedbackHandler = Cia402StateMachine::FeedbackHandler;

  // Throws what Cia402StateMachine throws (std::invalid_argument for a bad node id or config).
  Cia402Drive(boost::asio::io_context& io, can::CanTransport& transport, std::uint8_t node_id,
              DriveConfig config = {});
  ~Cia402Drive();
  Cia402Drive(const Cia402Drive&) = delete;
  Cia402Drive& operator=(const Cia402Drive&) = delete;

  std::uint8_t node_id() const { return machine_.node_id(); }
  const DriveConfig& config() const { return machine_.config(); }

  void set_fault_handler(FaultHandler handler) { machine_.set_fault_handler(std::move(handler)); }
  void set_fault_update_handler(FaultHandler handler) {
    machine_.set_fault_update_handler(std::move(handler));
  }
  void set_feedback_handler(FeedbackHandler handler) {
    machine_.set_feedback_handler(std::move(handler));
  }

  // Returns true when the frame belongs to this node (SDO reply, TPDO1, heartbeat, EMCY).
  bool handle_frame(const can::CanFrame& frame);
  // See Cia402StateMachine; a completion never runs inside the call that started it.
  void bring_up(Completion done);
  void fault_reset(Completion done);
  bool set_target_rpm(double rpm) { return machine_.set_target_rpm(rpm); }
  void stop() { machine_.stop(); }
  void quick_stop() { machine_.quick_stop(); }

  DrivePhase phase() const { return machine_.phase(); }
  DriveStatus status() const { return machine_.status(); }
  const std::optional<DriveFeedback>& feedback() const { return machine_.feedback(); }
  const std::optional<DriveFault>& last_fault() const { return machine_.last_fault(); }
  const Cia402StateMachine& machine() const { return machine_; }

 private:
  // Re-aims the timer at the machine's deadline after anything that may have moved it.
  void arm();

  boost::asio::steady_timer timer_;
  std::optional<SteadyTime> armed_;  // the expiry the timer waits for, if it waits
  Cia402StateMachine machine_;
  std::shared_ptr<int> alive_;  // handlers hold a weak_ptr: a drive destroyed first is skipped
};

}  // namespace relay::canopen
