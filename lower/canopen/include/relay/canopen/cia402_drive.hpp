#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "relay/can/can_transport.hpp"
#include "relay/canopen/drive_config.hpp"
#include "relay/canopen/drive_status.hpp"
#include "relay/canopen/emcy.hpp"
#include "relay/canopen/pdo.hpp"
#include "relay/canopen/sdo.hpp"

namespace relay::canopen {

// One CiA 402 drive in profile velocity mode, seen from the CANopen master. Single-threaded:
// every method and callback runs on the io_context thread. The owner feeds received frames in
// through handle_frame() (DriveBus does that for all its drives).
//
// Bring-up (each step confirmed by the drive, with timeout and retries):
//   NMT reset communication -> boot-up message (or NMT enter pre-operational when
//   reset_communication is off), SDO: RPDO1 and TPDO1 mapping by the CiA 301 procedure,
//   0x6060 = 3 and read back 0x6061, profile acceleration/deceleration, heartbeat producer
//   time (from then on the heartbeat is supervised), NMT start -> heartbeat "operational",
//   then controlword 0x80 edge (fault reset / disable voltage), 0x06, 0x07, 0x0F by RPDO1,
//   each confirmed by the state in TPDO1 or in an SDO read of 0x6041 sent with it.
class Cia402Drive {
 public:
  // Called once per bring_up()/fault_reset(); failure is nullopt on success.
  using Completion = std::function<void(const std::optional<DriveFault>& failure)>;
  using FaultHandler = std::function<void(const DriveFault&)>;
  using FeedbackHandler = std::function<void(const DriveFeedback&)>;

  // Throws std::invalid_argument for a node id outside 1..127 or an unusable config (unit
  // factor or accelerations not > 0, timeouts not > 0, negative retries, heartbeat timeout
  // not longer than the producer time).
  Cia402Drive(boost::asio::io_context& io, can::CanTransport& transport, std::uint8_t node_id,
              DriveConfig config = {});
  ~Cia402Drive();
  Cia402Drive(const Cia402Drive&) = delete;
  Cia402Drive& operator=(const Cia402Drive&) = delete;

  std::uint8_t node_id() const { return node_id_; }
  const DriveConfig& config() const { return config_; }

  // Every fault (EMCY with a non-zero code, fault state in TPDO1, heartbeat timeout, leaving
  // NMT operational, failed bring-up) is reported here as it is detected.
  void set_fault_handler(FaultHandler handler) { on_fault_ = std::move(handler); }
  void set_feedback_handler(FeedbackHandler handler) { on_feedback_ = std::move(handler); }

  // Returns true when the frame belongs to this node (SDO reply, TPDO1, heartbeat, EMCY).
  bool handle_frame(const can::CanFrame& frame);

  // Starts the bring-up sequence; any sequence already running completes with a failure.
  void bring_up(Completion done);
  // Clears a drive fault (controlword 0x80 edge, then shutdown / switch on / enable); a drive
  // that lost its heartbeat or failed bring-up is brought up again from the start.
  // Completes at once when the drive is enabled and has no fault.
  void fault_reset(Completion done);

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

 private:
  struct Step;
  void run_sequence(std::vector<Step> steps, DrivePhase phase, Completion done);
  void start_step();
  void send_step();
  void arm_step_timer(std::chrono::milliseconds timeout);
  void on_step_timeout();
  void step_succeeded();
  void fail_sequence(DriveFault fault);
  void finish_sequence(const std::optional<DriveFault>& failure);

  void on_sdo_response(const SdoResponse& response);
  void on_heartbeat(NmtState state);
  void on_tpdo1(const Tpdo1& pdo);
  void observe_statusword(std::uint16_t statusword);
  void on_emcy(const EmcyMessage& message);
  bool awaiting_boot_up() const;
  void arm_heartbeat_watch();
  void raise_fault(DriveFault fault);
  DriveFault make_fault(DriveFault::Kind kind, std::string description,
                        std::uint16_t error_code = 0, std::uint32_t abort_code = 0) const;

  std::vector<Step> bring_up_steps() const;
  std::vector<Step> enable_steps() const;
  void send_rpdo1(std::uint16_t controlword, double rpm);
  std::int32_t to_drive_units(double rpm) const;

  boost::asio::io_context& io_;
  can::CanTransport& transport_;
  std::uint8_t node_id_;
  DriveConfig config_;

  DrivePhase phase_ = DrivePhase::kIdle;
  std::optional<NmtState> nmt_state_;
  std::optional<DriveFeedback> feedback_;
  std::optional<DriveFault> last_fault_;
  double target_rpm_ = 0.0;
  std::uint16_t last_controlword_ = 0;

  std::vector<Step> steps_;
  std::size_t step_index_ = 0;
  int attempts_ = 0;
  bool sequence_running_ = false;
  Completion sequence_done_;

  bool needs_full_bring_up_ = true;
  std::uint64_t step_generation_ = 0;  // a timer expiry of an older step is ignored
  std::uint64_t heartbeat_generation_ = 0;
  bool heartbeat_watch_ = false;
  boost::asio::steady_timer step_timer_;
  boost::asio::steady_timer heartbeat_timer_;
  std::shared_ptr<int> alive_;  // handlers hold a weak_ptr: a drive destroyed first is skipped

  FaultHandler on_fault_;
  FeedbackHandler on_feedback_;
};

}  // namespace relay::canopen
