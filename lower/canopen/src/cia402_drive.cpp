#include "relay/canopen/cia402_drive.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/post.hpp>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/nmt.hpp"

namespace relay::canopen {

struct Cia402Drive::Step {
  enum class Kind { kNmt, kSdoWrite, kSdoReadExpect, kControlword, kWatchHeartbeat };
  Kind kind = Kind::kNmt;
  std::string what;  // for logs and failure descriptions

  NmtCommand nmt = NmtCommand::kStart;
  std::optional<NmtState> await_nmt;

  SdoWrite sdo;  // index/subindex (and the value for writes, the expected value for reads)

  std::uint16_t controlword = 0;
  bool edge = false;  // send the controlword with bit 7 cleared first (fault reset edge)
  std::optional<Cia402State> await_state;
};

namespace {

std::string hex(std::uint32_t value, int digits) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string text = "0x";
  for (int i = digits - 1; i >= 0; --i) text += kDigits[(value >> (4 * i)) & 0xF];
  return text;
}

std::string object_name(std::uint16_t index, std::uint8_t subindex) {
  return hex(index, 4) + ":" + hex(subindex, 2).substr(2);
}

std::uint32_t size_mask(std::uint8_t size_bytes) {
  return size_bytes >= 4 ? 0xFFFFFFFFu : ((1u << (8 * size_bytes)) - 1u);
}

}  // namespace

Cia402Drive::Cia402Drive(boost::asio::io_context& io, can::CanTransport& transport,
                         std::uint8_t node_id, DriveConfig config)
    : io_(io),
      transport_(transport),
      node_id_(node_id),
      config_(config),
      step_timer_(io),
      heartbeat_timer_(io),
      alive_(std::make_shared<int>(0)) {
  if (!is_valid_node_id(node_id)) {
    throw std::invalid_argument("Cia402Drive: node id " + std::to_string(node_id) +
                                " is outside 1..127");
  }
  if (!std::isfinite(config_.velocity_units_per_rpm) || config_.velocity_units_per_rpm <= 0.0) {
    throw std::invalid_argument("Cia402Drive: velocity_units_per_rpm must be finite and > 0");
  }
  for (double rate :
       {config_.profile_acceleration_rpm_per_s, config_.profile_deceleration_rpm_per_s}) {
    if (!std::isfinite(rate) || rate <= 0.0 ||
        rate * config_.velocity_units_per_rpm > 4294967295.0) {
      throw std::invalid_argument(
          "Cia402Drive: profile acceleration/deceleration must be > 0 and fit in u32 drive units");
    }
  }
  if (config_.sdo_retries < 0 || config_.state_retries < 0 || config_.sdo_timeout.count() <= 0 ||
      config_.state_timeout.count() <= 0) {
    throw std::invalid_argument("Cia402Drive: timeouts must be > 0 and retries >= 0");
  }
  if (config_.heartbeat_producer_ms != 0 &&
      config_.heartbeat_timeout <= std::chrono::milliseconds(config_.heartbeat_producer_ms)) {
    throw std::invalid_argument(
        "Cia402Drive: heartbeat_timeout must be longer than heartbeat_producer_ms");
  }
  if (config_.heartbeat_consumer_node_id != 0 &&
      (!is_valid_node_id(config_.heartbeat_consumer_node_id) ||
       config_.heartbeat_consumer_node_id == node_id ||
       config_.heartbeat_consumer_timeout_ms == 0)) {
    throw std::invalid_argument(
        "Cia402Drive: heartbeat consumer needs a producer node id in 1..127 other than the "
        "drive's own and a timeout > 0 ms");
  }
}

Cia402Drive::~Cia402Drive() {
  alive_.reset();
  step_timer_.cancel();
  heartbeat_timer_.cancel();
}

DriveStatus Cia402Drive::status() const {
  return DriveStatus{node_id_, phase_, nmt_state_, feedback_, target_rpm_};
}

bool Cia402Drive::handle_frame(const can::CanFrame& frame) {
  if (frame.extended) return false;
  if (node_of(frame.id, cob::kSdoTx) == node_id_) {
    if (const auto response = parse_sdo_response(frame)) {
      on_sdo_response(*response);
    } else {
      spdlog::warn("node {}: malformed SDO response {}", node_id_, can::to_string(frame));
    }
    return true;
  }
  if (node_of(frame.id, cob::kTpdo1) == node_id_) {
    if (const auto pdo = parse_tpdo1(frame)) {
      on_tpdo1(*pdo);
    } else {
      spdlog::warn("node {}: TPDO1 does not match the configured mapping: {}", node_id_,
                   can::to_string(frame));
    }
    return true;
  }
  if (node_of(frame.id, cob::kHeartbeat) == node_id_) {
    if (const auto heartbeat = parse_heartbeat(frame)) {
      on_heartbeat(heartbeat->state);
    } else {
      spdlog::warn("node {}: malformed heartbeat {}", node_id_, can::to_string(frame));
    }
    return true;
  }
  if (node_of(frame.id, cob::kEmcy) == node_id_) {
    if (const auto emcy = parse_emcy(frame)) {
      on_emcy(*emcy);
    } else {
      spdlog::warn("node {}: malformed EMCY {}", node_id_, can::to_string(frame));
    }
    return true;
  }
  return false;
}

// ---- Sequences ------------------------------------------------------------------------------

std::vector<Cia402Drive::Step> Cia402Drive::bring_up_steps() const {
  std::vector<Step> steps;
  Step nmt;
  nmt.kind = Step::Kind::kNmt;
  if (config_.reset_communication) {
    nmt.nmt = NmtCommand::kResetCommunication;
    nmt.await_nmt = NmtState::kBootUp;
    nmt.what = "NMT reset communication (awaiting boot-up)";
  } else {
    nmt.nmt = NmtCommand::kEnterPreOperational;
    nmt.what = "NMT enter pre-operational";
  }
  steps.push_back(nmt);

  auto add_write = [&steps](const SdoWrite& write, std::string what) {
    Step step;
    step.kind = Step::Kind::kSdoWrite;
    step.sdo = write;
    step.what = "SDO write " + object_name(write.index, write.subindex) + " (" + what + ")";
    steps.push_back(std::move(step));
  };
  for (const SdoWrite& write :
       pdo_mapping_writes(od::kRpdo1Communication, od::kRpdo1Mapping, cob::kRpdo1 + node_id_,
                          rpdo1_mapping(), kTransmissionTypeEvent)) {
    add_write(write, "RPDO1 mapping");
  }
  for (const SdoWrite& write : pdo_mapping_writes(
           od::kTpdo1Communication, od::kTpdo1Mapping, cob::kTpdo1 + node_id_, tpdo1_mapping(),
           config_.tpdo1_transmission_type, config_.tpdo1_event_timer_ms)) {
    add_write(write, "TPDO1 mapping");
  }
  add_write({od::kModesOfOperation, 0, static_cast<std::uint8_t>(kModeProfileVelocity), 1},
            "profile velocity mode");
  Step display;
  display.kind = Step::Kind::kSdoReadExpect;
  display.sdo = {od::kModesOfOperationDisplay, 0, static_cast<std::uint8_t>(kModeProfileVelocity),
                 1};
  display.what = "SDO read 0x6061:00 (modes of operation display = 3)";
  steps.push_back(display);
  const auto accel = static_cast<std::uint32_t>(
      std::lround(config_.profile_acceleration_rpm_per_s * config_.velocity_units_per_rpm));
  const auto decel = static_cast<std::uint32_t>(
      std::lround(config_.profile_deceleration_rpm_per_s * config_.velocity_units_per_rpm));
  add_write({od::kProfileAcceleration, 0, accel, 4}, "profile acceleration");
  add_write({od::kProfileDeceleration, 0, decel, 4}, "profile deceleration");
  add_write({od::kHeartbeatProducerTime, 0, config_.heartbeat_producer_ms, 2},
            "heartbeat producer time");
  if (config_.heartbeat_consumer_node_id != 0) {
    // Before NMT start and the enable steps, so the drive never runs unsupervised. Sub-index
    // 0 is the read-only entry count; entry 1 is the one every drive with 0x1016 has.
    const ConsumerHeartbeatEntry entry{config_.heartbeat_consumer_node_id,
                                       config_.heartbeat_consumer_timeout_ms};
    add_write({od::kConsumerHeartbeatTime, 1, entry.encode(), 4},
              "consumer heartbeat time of the master");
  }
  if (config_.heartbeat_producer_ms != 0) {
    Step watch;
    watch.kind = Step::Kind::kWatchHeartbeat;
    watch.what = "start heartbeat supervision";
    steps.push_back(watch);
  }

  Step start;
  start.kind = Step::Kind::kNmt;
  start.nmt = NmtCommand::kStart;
  if (config_.heartbeat_producer_ms != 0) start.await_nmt = NmtState::kOperational;
  start.what = "NMT start (awaiting heartbeat operational)";
  steps.push_back(start);

  for (Step& step : enable_steps()) steps.push_back(std::move(step));
  return steps;
}

std::vector<Cia402Drive::Step> Cia402Drive::enable_steps() const {
  std::vector<Step> steps;
  auto add = [&steps](std::uint16_t controlword, Cia402State state, std::string what) {
    Step step;
    step.kind = Step::Kind::kControlword;
    step.controlword = controlword;
    step.await_state = state;
    step.what = std::move(what);
    steps.push_back(std::move(step));
  };
  // From any state, 0x80 after a controlword with bit 7 clear ends in switch on disabled: it
  // resets a fault (rising edge) and otherwise means "disable voltage". Starting there makes
  // the sequence independent of what state an earlier session left the drive in.
  add(controlword::kFaultReset, Cia402State::kSwitchOnDisabled,
      "controlword fault reset (0x80 edge)");
  steps.back().edge = true;
  add(controlword::kShutdown, Cia402State::kReadyToSwitchOn, "controlword shutdown (0x06)");
  add(controlword::kSwitchOn, Cia402State::kSwitchedOn, "controlword switch on (0x07)");
  add(controlword::kEnableOperation, Cia402State::kOperationEnabled,
      "controlword enable operation (0x0F)");
  return steps;
}

void Cia402Drive::bring_up(Completion done) {
  if (sequence_running_) {
    finish_sequence(make_fault(DriveFault::Kind::kBringUpFailed, "superseded by a new bring-up"));
  }
  heartbeat_watch_ = false;
  ++heartbeat_generation_;
  heartbeat_timer_.cancel();
  needs_full_bring_up_ = true;
  target_rpm_ = 0.0;
  run_sequence(bring_up_steps(), DrivePhase::kBringingUp, std::move(done));
}

void Cia402Drive::fault_reset(Completion done) {
  if (sequence_running_) {
    finish_sequence(make_fault(DriveFault::Kind::kBringUpFailed, "superseded by a fault reset"));
  }
  if (phase_ == DrivePhase::kEnabled) {
    // Asio convention: a completion never runs inside the call that started the operation.
    if (done) {
      boost::asio::post(io_, [done = std::move(done), alive = std::weak_ptr<int>(alive_)] {
        if (!alive.expired()) done(std::nullopt);
      });
    }
    return;
  }
  if (needs_full_bring_up_ || phase_ == DrivePhase::kIdle) {
    bring_up(std::move(done));
    return;
  }
  target_rpm_ = 0.0;
  run_sequence(enable_steps(), DrivePhase::kResetting, std::move(done));
}

void Cia402Drive::run_sequence(std::vector<Step> steps, DrivePhase phase, Completion done) {
  steps_ = std::move(steps);
  step_index_ = 0;
  sequence_running_ = true;
  sequence_done_ = std::move(done);
  phase_ = phase;
  spdlog::info("node {}: {} ({} steps)", node_id_, to_string(phase), steps_.size());
  start_step();
}

void Cia402Drive::start_step() {
  if (step_index_ >= steps_.size()) {
    finish_sequence(std::nullopt);
    return;
  }
  attempts_ = 0;
  send_step();
}

void Cia402Drive::send_step() {
  const Step& step = steps_[step_index_];
  spdlog::debug("node {}: {} (attempt {})", node_id_, step.what, attempts_ + 1);
  switch (step.kind) {
    case Step::Kind::kNmt:
      transport_.send(make_nmt(step.nmt, node_id_));
      if (step.await_nmt) {
        arm_step_timer(config_.state_timeout);
      } else {
        step_succeeded();
      }
      return;
    case Step::Kind::kSdoWrite:
      transport_.send(make_sdo_download(node_id_, step.sdo.index, step.sdo.subindex, step.sdo.value,
                                        step.sdo.size_bytes));
      arm_step_timer(config_.sdo_timeout);
      return;
    case Step::Kind::kSdoReadExpect:
      transport_.send(make_sdo_upload_request(node_id_, step.sdo.index, step.sdo.subindex));
      arm_step_timer(config_.sdo_timeout);
      return;
    case Step::Kind::kControlword:
      if (step.edge) send_rpdo1(step.controlword & ~controlword::kFaultResetBit, 0.0);
      send_rpdo1(step.controlword, 0.0);
      if (step.await_state) {
        // TPDO1 reports a state change by itself; reading 0x6041 as well confirms a step that
        // changes nothing (already in the state) without waiting for the event timer.
        transport_.send(make_sdo_upload_request(node_id_, od::kStatusword, 0));
        arm_step_timer(config_.state_timeout);
      } else {
        step_succeeded();
      }
      return;
    case Step::Kind::kWatchHeartbeat:
      heartbeat_watch_ = true;
      arm_heartbeat_watch();
      step_succeeded();
      return;
  }
}

void Cia402Drive::arm_step_timer(std::chrono::milliseconds timeout) {
  const std::uint64_t generation = ++step_generation_;
  step_timer_.expires_after(timeout);
  step_timer_.async_wait(
      [this, alive = std::weak_ptr<int>(alive_), generation](const boost::system::error_code& ec) {
        if (ec || alive.expired() || generation != step_generation_) return;
        on_step_timeout();
      });
}

void Cia402Drive::on_step_timeout() {
  if (!sequence_running_) return;
  const Step& step = steps_[step_index_];
  const bool is_sdo = step.kind == Step::Kind::kSdoWrite || step.kind == Step::Kind::kSdoReadExpect;
  const int retries = is_sdo ? config_.sdo_retries : config_.state_retries;
  if (is_sdo) {
    // Tell the server we gave up on this transfer before starting a new one (CiA 301).
    transport_.send(
        make_sdo_client_abort(node_id_, step.sdo.index, step.sdo.subindex, sdo_abort::kTimeout));
  }
  if (attempts_ < retries) {
    ++attempts_;
    spdlog::warn("node {}: no answer to {}, retrying ({}/{})", node_id_, step.what, attempts_,
                 retries);
    send_step();
    return;
  }
  std::string description =
      "no answer to " + step.what + " after " + std::to_string(attempts_ + 1) + " attempt(s)";
  if (step.kind == Step::Kind::kControlword && feedback_ && feedback_->state) {
    description += "; drive state is " + std::string(to_string(*feedback_->state));
  }
  fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed, std::move(description), 0,
                           is_sdo ? sdo_abort::kTimeout : 0));
}

void Cia402Drive::step_succeeded() {
  ++step_generation_;
  step_timer_.cancel();
  ++step_index_;
  start_step();
}

void Cia402Drive::fail_sequence(DriveFault fault) {
  phase_ = DrivePhase::kFailed;
  needs_full_bring_up_ = true;
  last_fault_ = fault;
  spdlog::error("{}", fault.description);
  if (on_fault_) on_fault_(fault);
  finish_sequence(fault);
}

void Cia402Drive::finish_sequence(const std::optional<DriveFault>& failure) {
  ++step_generation_;
  step_timer_.cancel();
  sequence_running_ = false;
  steps_.clear();
  step_index_ = 0;
  if (!failure) {
    phase_ = DrivePhase::kEnabled;
    needs_full_bring_up_ = false;
    spdlog::info("node {}: operation enabled", node_id_);
  }
  Completion done = std::move(sequence_done_);
  sequence_done_ = nullptr;
  if (done) done(failure);
}

// ---- Received frames ------------------------------------------------------------------------

void Cia402Drive::on_sdo_response(const SdoResponse& response) {
  if (!sequence_running_) {
    spdlog::debug("node {}: unsolicited SDO response for {}", node_id_,
                  object_name(response.index, response.subindex));
    return;
  }
  const Step& step = steps_[step_index_];
  if (step.kind == Step::Kind::kControlword) {
    // Only a match counts: this reply may have been sampled before the drive processed the
    // RPDO sent just ahead of it (SDO and PDO are separate queues in many drives), so a
    // stale fault here is not evidence. TPDO1 remains the source for fault detection.
    if (response.kind == SdoResponse::Kind::kUploadExpedited && response.index == od::kStatusword &&
        response.subindex == 0 && step.await_state &&
        decode_statusword(static_cast<std::uint16_t>(response.value)) == step.await_state) {
      step_succeeded();
    }
    return;
  }
  const bool is_write = step.kind == Step::Kind::kSdoWrite;
  const bool is_read = step.kind == Step::Kind::kSdoReadExpect;
  if ((!is_write && !is_read) || response.index != step.sdo.index ||
      response.subindex != step.sdo.subindex) {
    spdlog::debug("node {}: SDO response for {} does not match the pending step", node_id_,
                  object_name(response.index, response.subindex));
    return;
  }
  switch (response.kind) {
    case SdoResponse::Kind::kAbort:
      fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed,
                               "SDO abort on " + step.what + ": " +
                                   std::string(sdo_abort_description(response.abort_code)) + " (" +
                                   hex(response.abort_code, 8) + ")",
                               0, response.abort_code));
      return;
    case SdoResponse::Kind::kDownloadAck:
      if (is_write) {
        step_succeeded();
      } else {
        spdlog::warn("node {}: download acknowledgement for an upload of {}", node_id_,
                     object_name(response.index, response.subindex));
      }
      return;
    case SdoResponse::Kind::kUploadExpedited: {
      if (!is_read) return;
      const std::uint32_t mask = size_mask(step.sdo.size_bytes);
      if ((response.value & mask) != (step.sdo.value & mask)) {
        fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed,
                                 step.what + ": drive reports " + std::to_string(response.value)));
        return;
      }
      step_succeeded();
      return;
    }
    case SdoResponse::Kind::kUploadSegmented:
      transport_.send(make_sdo_client_abort(node_id_, response.index, response.subindex,
                                            sdo_abort::kUnknownCommand));
      fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed,
                               step.what + ": drive answered with a segmented transfer, which "
                                           "this client does not implement"));
      return;
  }
}

void Cia402Drive::on_heartbeat(NmtState state) {
  const std::optional<NmtState> previous = nmt_state_;
  nmt_state_ = state;
  if (heartbeat_watch_) arm_heartbeat_watch();
  if (previous != state) {
    spdlog::debug("node {}: NMT {}", node_id_, to_string(state));
  }
  if (sequence_running_) {
    const Step& step = steps_[step_index_];
    if (step.kind == Step::Kind::kNmt && step.await_nmt == state) step_succeeded();
    return;
  }
  if ((phase_ == DrivePhase::kEnabled || phase_ == DrivePhase::kQuickStop) &&
      state != NmtState::kOperational) {
    needs_full_bring_up_ = true;
    raise_fault(make_fault(DriveFault::Kind::kNmtState,
                           "drive left NMT operational, now " + std::string(to_string(state))));
  }
}

void Cia402Drive::on_tpdo1(const Tpdo1& pdo) {
  DriveFeedback feedback;
  feedback.statusword = pdo.statusword;
  feedback.state = decode_statusword(pdo.statusword);
  feedback.actual_rpm = (config_.invert_direction ? -1.0 : 1.0) *
                        static_cast<double>(pdo.velocity_actual) / config_.velocity_units_per_rpm;
  feedback.received_at = std::chrono::steady_clock::now();
  const bool state_changed = !feedback_ || feedback_->state != feedback.state;
  feedback_ = feedback;
  if (on_feedback_) on_feedback_(feedback);
  if (state_changed && feedback.state) {
    spdlog::debug("node {}: CiA 402 state {}", node_id_, to_string(*feedback.state));
  }

  observe_statusword(pdo.statusword);
}

void Cia402Drive::observe_statusword(std::uint16_t statusword) {
  const std::optional<Cia402State> state = decode_statusword(statusword);
  const bool in_fault = state == Cia402State::kFault || state == Cia402State::kFaultReactionActive;
  if (sequence_running_) {
    const Step& step = steps_[step_index_];
    if (step.kind != Step::Kind::kControlword || !step.await_state) return;
    if (state == step.await_state) {
      step_succeeded();
    } else if (in_fault && step.await_state != Cia402State::kSwitchOnDisabled) {
      // Only the fault reset step may see a fault; any other step cannot make progress.
      raise_fault(
          make_fault(DriveFault::Kind::kFaultState, "drive is in fault during " + step.what));
    } else if (in_fault) {
      spdlog::info("node {}: clearing a drive fault (statusword {})", node_id_, hex(statusword, 4));
    }
    return;
  }
  if (in_fault && phase_ != DrivePhase::kFault && phase_ != DrivePhase::kFailed) {
    raise_fault(make_fault(
        DriveFault::Kind::kFaultState,
        "statusword " + hex(statusword, 4) + " reports " + std::string(to_string(*state))));
  }
}

void Cia402Drive::on_emcy(const EmcyMessage& message) {
  if (message.is_error_reset()) {
    spdlog::info("node {}: EMCY error reset (error register {})", node_id_,
                 hex(message.error_register, 2));
    return;
  }
  if (awaiting_boot_up()) {
    // A node sends in order, so an emergency that arrives before its boot-up message was
    // sent before the reset: it describes the state the reset and the bring-up's fault-reset
    // edge are about to clear. Failing the bring-up on it would make recovery from a fault
    // that stopped all four drives depend on how fast the bus drained their EMCYs.
    spdlog::warn("node {}: EMCY {} {} sent before the reset, ignored by the bring-up", node_id_,
                 hex(message.error_code, 4), emcy_error_description(message.error_code));
    return;
  }
  raise_fault(make_fault(DriveFault::Kind::kEmcy,
                         "EMCY " + hex(message.error_code, 4) + " " +
                             std::string(emcy_error_description(message.error_code)) +
                             " (error register " + hex(message.error_register, 2) + ")",
                         message.error_code));
}

bool Cia402Drive::awaiting_boot_up() const {
  if (!sequence_running_ || step_index_ >= steps_.size()) return false;
  const Step& step = steps_[step_index_];
  return step.kind == Step::Kind::kNmt && step.await_nmt == NmtState::kBootUp;
}

void Cia402Drive::arm_heartbeat_watch() {
  const std::uint64_t generation = ++heartbeat_generation_;
  heartbeat_timer_.expires_after(config_.heartbeat_timeout);
  heartbeat_timer_.async_wait(
      [this, alive = std::weak_ptr<int>(alive_), generation](const boost::system::error_code& ec) {
        if (ec || alive.expired() || generation != heartbeat_generation_ || !heartbeat_watch_) {
          return;
        }
        heartbeat_watch_ = false;
        needs_full_bring_up_ = true;
        raise_fault(make_fault(
            DriveFault::Kind::kHeartbeatTimeout,
            "no heartbeat for " + std::to_string(config_.heartbeat_timeout.count()) + " ms"));
      });
}

void Cia402Drive::raise_fault(DriveFault fault) {
  const bool was_faulted = phase_ == DrivePhase::kFault;
  last_fault_ = fault;
  phase_ = DrivePhase::kFault;
  target_rpm_ = 0.0;
  spdlog::error("{}", fault.description);
  // A fault stays one report even when EMCY, statusword and heartbeat all notice it, but each
  // distinct emergency message is passed on: its error code is the diagnosis.
  if (on_fault_ && (!was_faulted || fault.kind == DriveFault::Kind::kEmcy)) on_fault_(fault);
  if (sequence_running_) finish_sequence(fault);
}

DriveFault Cia402Drive::make_fault(DriveFault::Kind kind, std::string description,
                                   std::uint16_t error_code, std::uint32_t abort_code) const {
  DriveFault fault;
  fault.kind = kind;
  fault.node_id = node_id_;
  fault.error_code = error_code;
  fault.abort_code = abort_code;
  fault.description = "node " + std::to_string(node_id_) + ": " + description;
  fault.at = std::chrono::steady_clock::now();
  return fault;
}

// ---- Commands -------------------------------------------------------------------------------

std::int32_t Cia402Drive::to_drive_units(double rpm) const {
  const double sign = config_.invert_direction ? -1.0 : 1.0;
  const double units = std::round(sign * rpm * config_.velocity_units_per_rpm);
  constexpr double kMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  constexpr double kMin = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  return static_cast<std::int32_t>(std::clamp(units, kMin, kMax));
}

void Cia402Drive::send_rpdo1(std::uint16_t controlword, double rpm) {
  last_controlword_ = controlword;
  transport_.send(make_rpdo1(node_id_, Rpdo1{controlword, to_drive_units(rpm)}));
}

bool Cia402Drive::set_target_rpm(double rpm) {
  if (phase_ != DrivePhase::kEnabled || !std::isfinite(rpm)) return false;
  target_rpm_ = rpm;
  send_rpdo1(controlword::kEnableOperation, rpm);
  return true;
}

void Cia402Drive::stop() {
  target_rpm_ = 0.0;
  // Only meaningful while the drive may still be in operation enabled; a drive in fault or
  // silent does not act on PDOs anyway, and a drive being configured must not be started.
  if (phase_ == DrivePhase::kEnabled || phase_ == DrivePhase::kFault) {
    send_rpdo1(controlword::kEnableOperation, 0.0);
  }
}

void Cia402Drive::quick_stop() {
  target_rpm_ = 0.0;
  if (nmt_state_ != NmtState::kOperational) return;
  send_rpdo1(controlword::kQuickStop, 0.0);
  if (phase_ == DrivePhase::kEnabled) phase_ = DrivePhase::kQuickStop;
}

}  // namespace relay::canopen
