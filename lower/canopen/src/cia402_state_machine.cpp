#include "relay/canopen/cia402_state_machine.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "byte_order.hpp"
#include "hex.hpp"
#include "relay/canopen/cia402.hpp"
#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/nmt.hpp"

namespace relay::canopen {

using detail::hex;
using detail::object_name;

struct Cia402StateMachine::Step {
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

const DriveConfig& validated(std::uint8_t node_id, const DriveConfig& config) {
  if (!is_valid_node_id(node_id)) {
    throw std::invalid_argument("Cia402Drive: node id " + std::to_string(node_id) +
                                " is outside 1..127");
  }
  if (!std::isfinite(config.velocity_units_per_rpm) || config.velocity_units_per_rpm <= 0.0) {
    throw std::invalid_argument("Cia402Drive: velocity_units_per_rpm must be finite and > 0");
  }
  for (double rate :
       {config.profile_acceleration_rpm_per_s, config.profile_deceleration_rpm_per_s}) {
    if (!std::isfinite(rate) || rate <= 0.0 ||
        rate * config.velocity_units_per_rpm > 4294967295.0) {
      throw std::invalid_argument(
          "Cia402Drive: profile acceleration/deceleration must be > 0 and fit in u32 drive units");
    }
  }
  if (config.sdo_retries < 0 || config.state_retries < 0 || config.sdo_timeout.count() <= 0 ||
      config.state_timeout.count() <= 0) {
    throw std::invalid_argument("Cia402Drive: timeouts must be > 0 and retries >= 0");
  }
  if (config.heartbeat_producer_ms != 0 &&
      config.heartbeat_timeout <= std::chrono::milliseconds(config.heartbeat_producer_ms)) {
    throw std::invalid_argument(
        "Cia402Drive: heartbeat_timeout must be longer than heartbeat_producer_ms");
  }
  if (config.heartbeat_consumer_node_id != 0 &&
      (!is_valid_node_id(config.heartbeat_consumer_node_id) ||
       config.heartbeat_consumer_node_id == node_id || config.heartbeat_consumer_timeout_ms == 0)) {
    throw std::invalid_argument(
        "Cia402Drive: heartbeat consumer needs a producer node id in 1..127 other than the "
        "drive's own and a timeout > 0 ms");
  }
  return config;
}

}  // namespace

Cia402StateMachine::Cia402StateMachine(std::uint8_t node_id, DriveConfig config, SendFrame send)
    : node_id_(node_id),
      config_(validated(node_id, config)),
      send_(std::move(send)),
      sdo_(node_id, send_, config_.sdo_timeout, config_.sdo_retries),
      heartbeat_(config_.heartbeat_timeout),
      emcy_(node_id),
      alive_(std::make_shared<int>(0)) {}

Cia402StateMachine::~Cia402StateMachine() = default;

DriveStatus Cia402StateMachine::status() const {
  return DriveStatus{node_id_, phase_, heartbeat_.state(), feedback_, target_rpm_};
}

namespace {

// Hands a frame of the node to `handle` once `parse` decodes it; one that does not is logged
// with the reason, never thrown on: a garbled frame is an ordinary event on a real bus.
template <typename Parse, typename Handle>
void decode_then(std::uint8_t node_id, const can::CanFrame& frame, const char* what, Parse parse,
                 Handle handle) {
  const auto message = parse(frame);
  if (message) {
    handle(*message);
  } else {
    spdlog::warn("node {}: malformed {} {} ({})", node_id, what, can::to_string(frame),
                 to_string(message.error()));
  }
}

}  // namespace

bool Cia402StateMachine::handle_frame(const can::CanFrame& frame, SteadyTime now) {
  if (frame.extended) return false;
  now_ = now;
  if (node_of(frame.id, cob::kSdoTx) == node_id_) {
    decode_then(node_id_, frame, "SDO response", parse_sdo_response,
                [&](const SdoResponse& response) {
                  if (!sdo_.handle_response(response, now)) on_unsolicited_sdo(response);
                });
  } else if (node_of(frame.id, cob::kTpdo1) == node_id_) {
    // Malformed here means: not the mapping the bring-up configured.
    decode_then(node_id_, frame, "TPDO1", parse_tpdo1, [&](const Tpdo1& pdo) { on_tpdo1(pdo); });
  } else if (node_of(frame.id, cob::kHeartbeat) == node_id_) {
    decode_then(node_id_, frame, "heartbeat", parse_heartbeat,
                [&](const Heartbeat& heartbeat) { on_heartbeat(heartbeat.state); });
  } else if (node_of(frame.id, cob::kEmcy) == node_id_) {
    decode_then(node_id_, frame, "EMCY", parse_emcy,
                [&](const EmcyMessage& message) { on_emcy(message); });
  } else {
    return false;
  }
  return true;
}

std::optional<SteadyTime> Cia402StateMachine::deadline() const {
  std::optional<SteadyTime> next = earliest(sdo_.deadline(), heartbeat_.deadline());
  next = earliest(next, step_deadline_);
  return earliest(next, deferred_at_);
}

void Cia402StateMachine::tick(SteadyTime now) {
  now_ = now;
  const std::weak_ptr<int> alive = alive_;
  if (deferred_at_ && now >= *deferred_at_) {
    std::vector<Completion> due;
    due.swap(deferred_);
    deferred_at_.reset();
    for (Completion& done : due) {
      if (done) done(std::nullopt);
      if (alive.expired()) return;
    }
  }
  sdo_.tick(now);
  if (alive.expired()) return;
  if (step_deadline_ && now >= *step_deadline_) {
    step_deadline_.reset();
    on_step_timeout();
    if (alive.expired()) return;
  }
  if (heartbeat_.tick(now)) on_heartbeat_lost();
}

// ---- Sequences ------------------------------------------------------------------------------

std::vector<Cia402StateMachine::Step> Cia402StateMachine::bring_up_steps() const {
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

std::vector<Cia402StateMachine::Step> Cia402StateMachine::enable_steps() const {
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

bool Cia402StateMachine::supersede(SteadyTime now, const char* by) {
  now_ = now;
  if (!sequence_running_) return true;
  const std::weak_ptr<int> alive = alive_;
  finish_sequence(make_fault(DriveFault::Kind::kBringUpFailed, std::string("superseded by ") + by));
  return !alive.expired();
}

void Cia402StateMachine::bring_up(SteadyTime now, Completion done) {
  if (!supersede(now, "a new bring-up")) return;
  heartbeat_.stop();
  needs_full_bring_up_ = true;
  target_rpm_ = 0.0;
  run_sequence(bring_up_steps(), DrivePhase::kBringingUp, std::move(done));
}

void Cia402StateMachine::fault_reset(SteadyTime now, Completion done) {
  if (!supersede(now, "a fault reset")) return;
  if (phase_ == DrivePhase::kEnabled) {
    // Asio convention: a completion never runs inside the call that started the operation.
    deferred_.push_back(std::move(done));
    if (!deferred_at_) deferred_at_ = now;
    return;
  }
  if (needs_full_bring_up_ || phase_ == DrivePhase::kIdle) {
    bring_up(now, std::move(done));
    return;
  }
  target_rpm_ = 0.0;
  run_sequence(enable_steps(), DrivePhase::kResetting, std::move(done));
}

void Cia402StateMachine::run_sequence(std::vector<Step> steps, DrivePhase phase, Completion done) {
  // Whatever the channel was doing (a 0x603F read, a statusword probe) gives way.
  sdo_.cancel();
  steps_ = std::move(steps);
  step_index_ = 0;
  sequence_running_ = true;
  sequence_done_ = std::move(done);
  phase_ = phase;
  spdlog::info("node {}: {} ({} steps)", node_id_, to_string(phase), steps_.size());
  start_step();
}

const Cia402StateMachine::Step* Cia402StateMachine::current_step() const {
  if (!sequence_running_ || step_index_ >= steps_.size()) return nullptr;
  return &steps_[step_index_];
}

void Cia402StateMachine::start_step() {
  if (step_index_ >= steps_.size()) {
    finish_sequence(std::nullopt);
    return;
  }
  attempts_ = 0;
  send_step();
}

void Cia402StateMachine::send_step() {
  const Step& step = steps_[step_index_];
  switch (step.kind) {
    case Step::Kind::kNmt:
      spdlog::debug("node {}: {} (attempt {})", node_id_, step.what, attempts_ + 1);
      send_(make_nmt(step.nmt, node_id_));
      if (step.await_nmt) {
        step_deadline_ = now_ + config_.state_timeout;
      } else {
        step_succeeded();
      }
      return;
    case Step::Kind::kSdoWrite:
    case Step::Kind::kSdoReadExpect: {
      // Retries, their timeouts and the abort of a timed-out request are the client's.
      SdoTransfer transfer;
      transfer.kind = step.kind == Step::Kind::kSdoWrite ? SdoTransfer::Kind::kDownload
                                                         : SdoTransfer::Kind::kUpload;
      transfer.index = step.sdo.index;
      transfer.subindex = step.sdo.subindex;
      transfer.value = step.sdo.value;
      transfer.size_bytes = step.sdo.size_bytes;
      sdo_.cancel();
      sdo_.start(
          transfer, now_, [this](const SdoOutcome& outcome) { on_sdo_step_done(outcome); },
          step.what);
      return;
    }
    case Step::Kind::kControlword:
      spdlog::debug("node {}: {} (attempt {})", node_id_, step.what, attempts_ + 1);
      if (step.edge) send_rpdo1(step.controlword & ~controlword::kFaultResetBit, 0.0);
      send_rpdo1(step.controlword, 0.0);
      if (step.await_state) {
        // TPDO1 reports a state change by itself; reading 0x6041 as well confirms a step that
        // changes nothing (already in the state) without waiting for the event timer. The
        // step's own timeout supervises both, so the read has none of its own.
        SdoTransfer probe;
        probe.index = od::kStatusword;
        probe.supervised = false;
        sdo_.cancel();
        sdo_.start(probe, now_, [this](const SdoOutcome& outcome) {
          if (outcome.status != SdoOutcome::Status::kDone) return;
          SdoResponse reply;
          reply.kind = SdoResponse::Kind::kUploadExpedited;
          reply.index = od::kStatusword;
          reply.value = outcome.value;
          on_statusword_reply(reply);
        });
        step_deadline_ = now_ + config_.state_timeout;
      } else {
        step_succeeded();
      }
      return;
    case Step::Kind::kWatchHeartbeat:
      heartbeat_.start(now_);
      step_succeeded();
      return;
  }
}

void Cia402StateMachine::on_step_timeout() {
  const Step* step = current_step();
  if (step == nullptr) return;
  if (attempts_ < config_.state_retries) {
    ++attempts_;
    spdlog::warn("node {}: no answer to {}, retrying ({}/{})", node_id_, step->what, attempts_,
                 config_.state_retries);
    send_step();
    return;
  }
  std::string description =
      "no answer to " + step->what + " after " + std::to_string(attempts_ + 1) + " attempt(s)";
  if (step->kind == Step::Kind::kControlword && feedback_ && feedback_->state) {
    description += "; drive state is " + std::string(to_string(*feedback_->state));
  }
  fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed, std::move(description)));
}

void Cia402StateMachine::on_sdo_step_done(const SdoOutcome& outcome) {
  const Step* step = current_step();
  if (step == nullptr) return;
  switch (outcome.status) {
    case SdoOutcome::Status::kDone:
      if (step->kind == Step::Kind::kSdoReadExpect) {
        const std::uint32_t mask = detail::size_mask(step->sdo.size_bytes);
        if ((outcome.value & mask) != (step->sdo.value & mask)) {
          fail_sequence(
              make_fault(DriveFault::Kind::kBringUpFailed,
                         step->what + ": drive reports " + std::to_string(outcome.value)));
          return;
        }
      }
      step_succeeded();
      return;
    case SdoOutcome::Status::kAborted:
      fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed,
                               "SDO abort on " + step->what + ": " +
                                   std::string(sdo_abort_description(outcome.abort_code)) + " (" +
                                   hex(outcome.abort_code, 8) + ")",
                               0, outcome.abort_code));
      return;
    case SdoOutcome::Status::kTimedOut:
      fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed,
                               "no answer to " + step->what + " after " +
                                   std::to_string(outcome.attempts) + " attempt(s)",
                               0, sdo_abort::kTimeout));
      return;
    case SdoOutcome::Status::kSegmented:
      fail_sequence(make_fault(DriveFault::Kind::kBringUpFailed,
                               step->what + ": drive answered with a segmented transfer, which "
                                            "this client does not implement"));
      return;
  }
}

void Cia402StateMachine::on_statusword_reply(const SdoResponse& response) {
  const Step* step = current_step();
  if (step == nullptr || step->kind != Step::Kind::kControlword) return;
  // Only a match counts: this reply may have been sampled before the drive processed the
  // RPDO sent just ahead of it (SDO and PDO are separate queues in many drives), so a
  // stale fault here is not evidence. TPDO1 remains the source for fault detection.
  if (response.kind == SdoResponse::Kind::kUploadExpedited && response.index == od::kStatusword &&
      response.subindex == 0 && step->await_state &&
      decode_statusword(static_cast<std::uint16_t>(response.value)) == step->await_state) {
    step_succeeded();
  }
}

void Cia402StateMachine::step_succeeded() {
  step_deadline_.reset();
  ++step_index_;
  start_step();
}

void Cia402StateMachine::fail_sequence(DriveFault fault) {
  phase_ = DrivePhase::kFailed;
  needs_full_bring_up_ = true;
  last_fault_ = fault;
  spdlog::error("{}", fault.description);
  const std::weak_ptr<int> alive = alive_;
  if (on_fault_) on_fault_(fault);
  if (alive.expired()) return;
  finish_sequence(fault);
}

void Cia402StateMachine::finish_sequence(const std::optional<DriveFault>& failure) {
  step_deadline_.reset();
  // The sequence's own transfer or statusword probe ends with it; a late answer is unsolicited.
  sdo_.cancel();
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

void Cia402StateMachine::on_unsolicited_sdo(const SdoResponse& response) {
  const Step* step = current_step();
  if (step == nullptr) {
    spdlog::debug("node {}: unsolicited SDO response for {}", node_id_,
                  object_name(response.index, response.subindex));
    return;
  }
  if (step->kind == Step::Kind::kControlword) {
    // A reply to an earlier attempt's statusword read counts as well.
    on_statusword_reply(response);
    return;
  }
  spdlog::debug("node {}: SDO response for {} does not match the pending step", node_id_,
                object_name(response.index, response.subindex));
}

void Cia402StateMachine::on_heartbeat(NmtState state) {
  const HeartbeatEvent event = heartbeat_.handle_heartbeat(state, now_);
  if (event.changed()) spdlog::debug("node {}: NMT {}", node_id_, to_string(state));
  if (sequence_running_) {
    const Step* step = current_step();
    if (step != nullptr && step->kind == Step::Kind::kNmt && step->await_nmt == state) {
      step_succeeded();
    }
    return;
  }
  if ((phase_ == DrivePhase::kEnabled || phase_ == DrivePhase::kQuickStop) &&
      state != NmtState::kOperational) {
    needs_full_bring_up_ = true;
    raise_fault(make_fault(DriveFault::Kind::kNmtState,
                           "drive left NMT operational, now " + std::string(to_string(state))));
  }
}

void Cia402StateMachine::on_heartbeat_lost() {
  needs_full_bring_up_ = true;
  raise_fault(
      make_fault(DriveFault::Kind::kHeartbeatTimeout,
                 "no heartbeat for " + std::to_string(heartbeat_.timeout().count()) + " ms"));
}

void Cia402StateMachine::on_tpdo1(const Tpdo1& pdo) {
  DriveFeedback feedback;
  feedback.statusword = pdo.statusword;
  feedback.state = decode_statusword(pdo.statusword);
  feedback.actual_rpm = (config_.invert_direction ? -1.0 : 1.0) *
                        static_cast<double>(pdo.velocity_actual) / config_.velocity_units_per_rpm;
  feedback.received_at = now_;
  const bool state_changed = !feedback_ || feedback_->state != feedback.state;
  feedback_ = feedback;
  const std::weak_ptr<int> alive = alive_;
  if (on_feedback_) on_feedback_(feedback);
  if (alive.expired()) return;
  if (state_changed && feedback.state) {
    spdlog::debug("node {}: CiA 402 state {}", node_id_, to_string(*feedback.state));
  }
  observe_statusword(pdo.statusword);
}

void Cia402StateMachine::observe_statusword(std::uint16_t statusword) {
  const std::optional<Cia402State> state = decode_statusword(statusword);
  const bool in_fault = state == Cia402State::kFault || state == Cia402State::kFaultReactionActive;
  if (sequence_running_) {
    const Step* step = current_step();
    if (step == nullptr || step->kind != Step::Kind::kControlword || !step->await_state) return;
    if (state == step->await_state) {
      step_succeeded();
    } else if (in_fault && step->await_state != Cia402State::kSwitchOnDisabled) {
      // Only the fault reset step may see a fault; any other step cannot make progress.
      raise_fault(
          make_fault(DriveFault::Kind::kFaultState, "drive is in fault during " + step->what));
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

void Cia402StateMachine::on_emcy(const EmcyMessage& message) {
  const EmcyReport report = emcy_.handle(message, awaiting_boot_up());
  if (report.kind != EmcyReport::Kind::kFault) return;
  raise_fault(make_fault(DriveFault::Kind::kEmcy, report.description, report.error_code));
}

bool Cia402StateMachine::awaiting_boot_up() const {
  const Step* step = current_step();
  return step != nullptr && step->kind == Step::Kind::kNmt && step->await_nmt == NmtState::kBootUp;
}

void Cia402StateMachine::raise_fault(DriveFault fault) {
  const bool was_faulted = phase_ == DrivePhase::kFault;
  last_fault_ = fault;
  phase_ = DrivePhase::kFault;
  target_rpm_ = 0.0;
  spdlog::error("{}", fault.description);
  const std::weak_ptr<int> alive = alive_;
  // A fault stays one report even when EMCY, statusword and heartbeat all notice it, but each
  // distinct emergency message is passed on: its error code is the diagnosis.
  if (on_fault_ && (!was_faulted || fault.kind == DriveFault::Kind::kEmcy)) on_fault_(fault);
  if (alive.expired()) return;
  if (sequence_running_) {
    finish_sequence(fault);
    if (alive.expired()) return;
  }
  // After the report (which stopped the wheels), never before it.
  if (fault.kind == DriveFault::Kind::kFaultState && phase_ == DrivePhase::kFault) {
    read_error_code();
  }
}

void Cia402StateMachine::read_error_code() {
  if (sdo_.busy() || sequence_running_) return;
  SdoTransfer transfer;
  transfer.index = od::kErrorCode;
  const SteadyTime fault_at = last_fault_->at;
  sdo_.start(
      transfer, now_,
      [this, fault_at](const SdoOutcome& outcome) {
        if (outcome.status != SdoOutcome::Status::kDone || !last_fault_ ||
            last_fault_->at != fault_at || last_fault_->kind != DriveFault::Kind::kFaultState) {
          return;
        }
        const auto code = static_cast<std::uint16_t>(outcome.value);
        last_fault_->error_code = code;
        last_fault_->description += "; error code 0x603F = " + hex(code, 4) + " " +
                                    std::string(emcy_error_description(code));
        spdlog::error("{}", last_fault_->description);
        if (on_fault_update_) on_fault_update_(*last_fault_);
      },
      "SDO read 0x603F:00 (error code)");
}

DriveFault Cia402StateMachine::make_fault(DriveFault::Kind kind, std::string description,
                                          std::uint16_t error_code,
                                          std::uint32_t abort_code) const {
  DriveFault fault;
  fault.kind = kind;
  fault.node_id = node_id_;
  fault.error_code = error_code;
  fault.abort_code = abort_code;
  fault.description = "node " + std::to_string(node_id_) + ": " + description;
  fault.at = now_;
  return fault;
}

// ---- Commands -------------------------------------------------------------------------------

std::int32_t Cia402StateMachine::to_drive_units(double rpm) const {
  const double sign = config_.invert_direction ? -1.0 : 1.0;
  const double units = std::round(sign * rpm * config_.velocity_units_per_rpm);
  constexpr double kMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  constexpr double kMin = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  return static_cast<std::int32_t>(std::clamp(units, kMin, kMax));
}

void Cia402StateMachine::send_rpdo1(std::uint16_t controlword, double rpm) {
  send_(make_rpdo1(node_id_, Rpdo1{controlword, to_drive_units(rpm)}));
}

bool Cia402StateMachine::set_target_rpm(double rpm) {
  if (phase_ != DrivePhase::kEnabled || !std::isfinite(rpm)) return false;
  target_rpm_ = rpm;
  send_rpdo1(controlword::kEnableOperation, rpm);
  return true;
}

void Cia402StateMachine::stop() {
  target_rpm_ = 0.0;
  // Only meaningful while the drive may still be in operation enabled; a drive in fault or
  // silent does not act on PDOs anyway, and a drive being configured must not be started.
  if (phase_ == DrivePhase::kEnabled || phase_ == DrivePhase::kFault) {
    send_rpdo1(controlword::kEnableOperation, 0.0);
  }
}

void Cia402StateMachine::quick_stop() {
  target_rpm_ = 0.0;
  if (heartbeat_.state() != NmtState::kOperational) return;
  send_rpdo1(controlword::kQuickStop, 0.0);
  if (phase_ == DrivePhase::kEnabled) phase_ = DrivePhase::kQuickStop;
}

}  // namespace relay::canopen
