#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "relay/can/can_frame.hpp"
#include "relay/canopen/drive_config.hpp"
#include "relay/canopen/drive_status.hpp"
#include "relay/canopen/emcy_handler.hpp"
#include "relay/canopen/heartbeat_consumer.hpp"
#include "relay/canopen/pdo.hpp"
#include "relay/canopen/sdo_client.hpp"
#include "relay/canopen/service_time.hpp"

namespace relay::canopen {

// One CiA 402 drive in profile velocity mode, seen from the CANopen master, on top of the
// node's SdoClient, HeartbeatConsumer and EmcyHandler. No timer, no clock (service_time.hpp):
// Cia402Drive runs it on an io_context, tests on a fake time.
//
// Bring-up (each step confirmed by the drive, with timeout and retries):
//   NMT reset communication -> boot-up message (or NMT enter pre-operational when
//   reset_communication is off), SDO: RPDO1 and TPDO1 mapping by the CiA 301 procedure,
//   0x6060 = 3 and read back 0x6061, profile acceleration/deceleration, heartbeat producer
//   time (from then on the heartbeat is supervised), NMT start -> heartbeat "operational",
//   then controlword 0x80 edge (fault reset / disable voltage), 0x06, 0x07, 0x0F by RPDO1,
//   each confirmed by the state in TPDO1 or in an SDO read of 0x6041 sent with it.
//
// After a fault seen in the statusword, the drive's error code 0x603F is read by SDO when the
// channel is free; the fault is reported at once all the same (stopping never waits for it) and
// the code, once read, is added to last_fault() and passed to the fault update handler.
class Cia402StateMachine {
 public:
  // Called once per bring_up()/fault_reset(); failure is nullopt on success.
  using Completion = std::function<void(const std::optional<DriveFault>& failure)>;
  using FaultHandler = std::function<void(const DriveFault&)>;
  using FeedbackHandler = std::function<void(const DriveFeedback&)>;

  // Throws std::invalid_argument for a node id outside 1..127 or an unusable config (unit
  // factor or accelerations not > 0, timeouts not > 0, negative retries, heartbeat timeout
  // not longer than the producer time, a bad heartbeat consumer setting).
  Cia402StateMachine(std::uint8_t node_id, DriveConfig config, SendFrame send);
  ~Cia402StateMachine();
  Cia402StateMachine(const Cia402StateMachine&) = delete;
  Cia402StateMachine& operator=(const Cia402StateMachine&) = delete;

  std::uint8_t node_id() const { return node_id_; }
  const DriveConfig& config() const { return config_; }

  // Every fault (EMCY with a non-zero code, fault state in TPDO1, heartbeat timeout, leaving
  // NMT operational, failed bring-up) is reported here as it is detected.
  void set_fault_handler(FaultHandler handler) { on_fault_ = std::move(handler); }
  // A fault reported before, now with the drive's 0x603F error code (same node, kind and `at`).
  void set_fault_update_handler(FaultHandler handler) { on_fault_update_ = std::move(handler); }
  void set_feedback_handler(FeedbackHandler handler) { on_feedback_ = std::move(handler); }

  // Returns true when the frame belongs to this node (SDO reply, TPDO1, heartbeat, EMCY).
  bool handle_frame(const can::CanFrame& frame, SteadyTime now);
  // Timeouts, retries and deferred completions that are due at `now`.
  void tick(SteadyTime now);
  // When tick() next has something to do; nullopt when nothing is waiting.
  std::optional<SteadyTime> deadline() const;

  // Starts the bring-up sequence; any sequence already running completes with a failure.
  void bring_up(SteadyTime now, Completion done);
  // Clears a drive fault (controlword 0x80 edge, then shutdown / switch on / enable); a drive
  // that lost its heartbeat or failed bring-up is brought up again from the start. A drive
  // that is enabled and has no fault completes at the next tick(), never inside this call.
  void fault_reset(SteadyTime now, Completion done);

  // Sends RPDO1 (enable operation + target). Refused (false) unless the phase is kEnabled,
  // or when rpm is not finite. rpm beyond the i32 range of the drive units is clamped.
  bool set_target_rpm(double rpm);
  // Zero velocity with operation still enabled (controlled stop at the profile deceleration).
  // Sent in any phase in which the drive may still be enabled, including kFault.
  void stop();
  // Controlword quick stop: the drive brakes at its quick-stop deceleration and leaves
  // operation enabled, so set_target_rpm is refused until fault_reset().
  void quick_stop();

  DrivePhase phase() const { return phase_; }
  DriveStatus status() const;
  const std::optional<DriveFeedback>& feedback() const { return feedback_; }
  const std::optional<DriveFault>& last_fault() const { return last_fault_; }
  const SdoClient& sdo() const { return sdo_; }
  const HeartbeatConsumer& heartbeat() const { return heartbeat_; }
  const EmcyHandler& emcy() const { return emcy_; }

 private:
  struct Step;
  // Ends a running sequence with a failure; false when its completion destroyed this object.
  bool supersede(SteadyTime now, const char* by);
  void run_sequence(std::vector<Step> steps, DrivePhase phase, Completion done);
  void start_step();
  void send_step();
  void on_step_timeout();
  void on_sdo_step_done(const SdoOutcome& outcome);
  void on_statusword_reply(const SdoResponse& response);
  void step_succeeded();
  void fail_sequence(DriveFault fault);
  void finish_sequence(const std::optional<DriveFault>& failure);
  const Step* current_step() const;

  void on_unsolicited_sdo(const SdoResponse& response);
  void on_heartbeat(NmtState state);
  void on_heartbeat_lost();
  void on_tpdo1(const Tpdo1& pdo);
  void observe_statusword(std::uint16_t statusword);
  void on_emcy(const EmcyMessage& message);
  bool awaiting_boot_up() const;
  void raise_fault(DriveFault fault);
  void read_error_code();
  DriveFault make_fault(DriveFault::Kind kind, std::string description,
                        std::uint16_t error_code = 0, std::uint32_t abort_code = 0) const;

  std::vector<Step> bring_up_steps() const;
  std::vector<Step> enable_steps() const;
  void send_rpdo1(std::uint16_t controlword, double rpm);
  std::int32_t to_drive_units(double rpm) const;

  std::uint8_t node_id_;
  DriveConfig config_;
  SendFrame send_;
  SdoClient sdo_;
  HeartbeatConsumer heartbeat_;
  EmcyHandler emcy_;
  SteadyTime now_{};  // of the call being handled: the time stamp of faults and feedback

  DrivePhase phase_ = DrivePhase::kIdle;
  std::optional<DriveFeedback> feedback_;
  std::optional<DriveFault> last_fault_;
  double target_rpm_ = 0.0;

  std::vector<Step> steps_;
  std::size_t step_index_ = 0;
  int attempts_ = 0;  // retries of the current NMT / controlword step
  std::optional<SteadyTime> step_deadline_;
  bool sequence_running_ = false;
  Completion sequence_done_;
  bool needs_full_bring_up_ = true;

  std::vector<Completion> deferred_;  // fault_reset() of an enabled drive, run by tick()
  std::optional<SteadyTime> deferred_at_;

  std::shared_ptr<int> alive_;  // a callback that destroys this object ends tick() there

  FaultHandler on_fault_;
  FaultHandler on_fault_update_;
  FeedbackHandler on_feedback_;
};

}  // namespace relay::canopen
