#include "relay/sim_drive/simulated_drive.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "relay/canopen/cob_id.hpp"
#include "relay/canopen/emcy.hpp"
#include "relay/canopen/sdo.hpp"

namespace relay::sim_drive {

using canopen::Cia402Command;
using canopen::Cia402State;
using canopen::NmtState;
namespace od = canopen::od;
namespace abort_code = canopen::sdo_abort;

namespace {

constexpr std::uint32_t kDeviceType = 0x00020192;  // CiA 402 profile, servo drive
constexpr std::uint32_t kProductCode = 0x00000402;
constexpr std::uint32_t kRevision = 0x00010000;
constexpr double kStandstillRpm = 0.5;

std::optional<std::uint8_t> mappable_bits(std::uint16_t index, bool receive) {
  if (receive) {
    if (index == od::kControlword) return 16;
    if (index == od::kTargetVelocity) return 32;
    if (index == od::kModesOfOperation) return 8;
  } else {
    if (index == od::kStatusword) return 16;
    if (index == od::kVelocityActualValue) return 32;
    if (index == od::kModesOfOperationDisplay) return 8;
    if (index == od::kErrorCode) return 16;
  }
  return std::nullopt;
}

std::uint8_t error_register_for(std::uint16_t error_code) {
  std::uint8_t reg = 0x01;  // generic error is set whenever any error is present
  switch (error_code & 0xF000) {
    case 0x2000:
      reg |= 0x02;
      break;
    case 0x3000:
      reg |= 0x04;
      break;
    case 0x4000:
      reg |= 0x08;
      break;
    default:
      break;
  }
  if ((error_code & 0xFF00) == 0x8100) reg |= 0x10;
  return reg;
}

std::uint32_t mask_for(std::uint8_t size_bytes) {
  return size_bytes >= 4 ? 0xFFFFFFFFu : ((1u << (8 * size_bytes)) - 1u);
}

}  // namespace

SimulatedDrive::SimulatedDrive(std::uint8_t node_id, FrameSink sink, SimulatedDriveConfig config)
    : node_id_(node_id), sink_(std::move(sink)), config_(config) {
  if (!canopen::is_valid_node_id(node_id)) {
    throw std::invalid_argument("SimulatedDrive: node id " + std::to_string(node_id) +
                                " is outside 1..127");
  }
  reset_application();
  reset_communication();
}

void SimulatedDrive::reset_communication() {
  heartbeat_ms_ = config_.heartbeat_ms;
  // CiA 402 predefined mapping: RPDO1 = controlword, TPDO1 = statusword, both valid.
  rpdo_cob_ = canopen::cob::kRpdo1 + node_id_;
  rpdo_type_ = 255;
  rpdo_entries_ = {};
  rpdo_entries_[0] = canopen::PdoMappingEntry{od::kControlword, 0, 16}.encode();
  rpdo_map_count_ = 1;
  tpdo_cob_ = canopen::cob::kTpdo1 + node_id_;
  tpdo_type_ = 255;
  tpdo_inhibit_100us_ = 0;
  tpdo_event_timer_ms_ = 0;
  tpdo_entries_ = {};
  tpdo_entries_[0] = canopen::PdoMappingEntry{od::kStatusword, 0, 16}.encode();
  tpdo_map_count_ = 1;
  consumer_heartbeat_ = 0;
  consumer_last_seen_.reset();
  consumer_error_ = false;
  last_sent_statusword_.reset();
  sync_count_ = 0;
}

void SimulatedDrive::reset_application() {
  // The power stage self-test passes at once: not ready to switch on -> switch on disabled.
  state_ = Cia402State::kSwitchOnDisabled;
  controlword_ = 0;
  mode_ = 0;
  target_velocity_ = 0;
  actual_velocity_ = 0.0;
  profile_acceleration_ = config_.profile_acceleration;
  profile_deceleration_ = config_.profile_deceleration;
  quick_stop_deceleration_ = config_.quick_stop_deceleration;
  error_code_ = 0;
  error_register_ = 0;
}

bool SimulatedDrive::rpdo1_valid() const {
  return (rpdo_cob_ & canopen::kPdoInvalidBit) == 0;
}
bool SimulatedDrive::tpdo1_valid() const {
  return (tpdo_cob_ & canopen::kPdoInvalidBit) == 0;
}

std::vector<canopen::PdoMappingEntry> SimulatedDrive::rpdo1_mapping() const {
  std::vector<canopen::PdoMappingEntry> mapping;
  for (std::uint8_t i = 0; i < rpdo_map_count_; ++i) {
    mapping.push_back(canopen::PdoMappingEntry::decode(rpdo_entries_[i]));
  }
  return mapping;
}

std::vector<canopen::PdoMappingEntry> SimulatedDrive::tpdo1_mapping() const {
  std::vector<canopen::PdoMappingEntry> mapping;
  for (std::uint8_t i = 0; i < tpdo_map_count_; ++i) {
    mapping.push_back(canopen::PdoMappingEntry::decode(tpdo_entries_[i]));
  }
  return mapping;
}

std::uint16_t SimulatedDrive::statusword() const {
  std::uint16_t word = canopen::statusword_bits(state_) | canopen::statusword::kRemote;
  switch (state_) {
    case Cia402State::kReadyToSwitchOn:
    case Cia402State::kSwitchedOn:
    case Cia402State::kOperationEnabled:
    case Cia402State::kQuickStopActive:
    case Cia402State::kFaultReactionActive:
      word |= canopen::statusword::kVoltageEnabled;
      break;
    default:
      break;
  }
  if (state_ == Cia402State::kOperationEnabled) {
    const bool halted = (controlword_ & canopen::controlword::kHaltBit) != 0;
    const double goal = halted ? 0.0 : static_cast<double>(target_velocity_);
    if (std::abs(actual_velocity_ - goal) < kStandstillRpm) {
      word |= canopen::statusword::kTargetReached;
    }
  }
  if (std::abs(actual_velocity_) < kStandstillRpm) word |= canopen::statusword::kSpeedZero;
  return word;
}

// ---- Output ---------------------------------------------------------------------------------

void SimulatedDrive::emit(const can::CanFrame& frame) {
  if (silent_ || !powered_) return;
  if (sink_) sink_(frame);
}

void SimulatedDrive::send_boot_up(SimTime now) {
  emit(canopen::make_heartbeat(node_id_, NmtState::kBootUp));
  last_heartbeat_ = now;
}

void SimulatedDrive::send_heartbeat(SimTime now) {
  emit(canopen::make_heartbeat(node_id_, nmt_state_));
  last_heartbeat_ = now;
}

void SimulatedDrive::send_tpdo1(SimTime now) {
  can::CanFrame frame;
  frame.id = tpdo_cob_ & 0x7FF;
  std::size_t offset = 0;
  for (const canopen::PdoMappingEntry& entry : tpdo1_mapping()) {
    const Access access = read_object(entry.index, entry.subindex);
    const std::size_t size = entry.bit_length / 8;
    for (std::size_t i = 0; i < size && offset < frame.data.size(); ++i, ++offset) {
      frame.data[offset] = static_cast<std::uint8_t>((access.value >> (8 * i)) & 0xFF);
    }
  }
  frame.dlc = static_cast<std::uint8_t>(offset);
  emit(frame);
  last_tpdo_ = now;
  last_sent_statusword_ = statusword();
}

void SimulatedDrive::after_change(SimTime now) {
  if (nmt_state_ != NmtState::kOperational || !tpdo1_valid() || tpdo_type_ < 254) return;
  if (last_sent_statusword_ != statusword()) send_tpdo1(now);
}

// ---- Input ----------------------------------------------------------------------------------

void SimulatedDrive::power_on(SimTime now) {
  reset_application();
  reset_communication();
  powered_ = true;
  last_tick_ = now;
  send_boot_up(now);
  nmt_state_ = NmtState::kPreOperational;
}

void SimulatedDrive::receive(const can::CanFrame& frame, SimTime now) {
  if (!powered_ || silent_ || frame.extended || frame.remote) return;
  if (frame.id == canopen::cob::kNmt) {
    if (const auto message = canopen::parse_nmt(frame)) {
      if (message->node_id == 0 || message->node_id == node_id_) handle_nmt(*message, now);
    }
    return;
  }
  // Heartbeat consumption is NMT error control: it runs in every NMT state, stopped included.
  if (const auto entry = canopen::ConsumerHeartbeatEntry::decode(consumer_heartbeat_);
      entry && entry->in_use() && frame.id == canopen::cob::kHeartbeat + entry->producer_node_id &&
      frame.dlc == 1) {
    on_consumed_heartbeat(now);
    return;
  }
  if (nmt_state_ == NmtState::kStopped) return;
  if (frame.id == canopen::cob::kSync) {
    if (nmt_state_ == NmtState::kOperational && tpdo1_valid() && tpdo_type_ >= 1 &&
        tpdo_type_ <= 240 && ++sync_count_ >= tpdo_type_) {
      sync_count_ = 0;
      send_tpdo1(now);
    }
    return;
  }
  if (frame.id == canopen::cob::kSdoRx + node_id_) {
    handle_sdo(frame, now);
    return;
  }
  if (rpdo1_valid() && frame.id == (rpdo_cob_ & 0x7FF)) {
    if (nmt_state_ == NmtState::kOperational) handle_rpdo1(frame, now);
    return;
  }
}

void SimulatedDrive::handle_nmt(const canopen::NmtMessage& message, SimTime now) {
  switch (message.command) {
    case canopen::NmtCommand::kStart:
      set_nmt_state(NmtState::kOperational, now);
      return;
    case canopen::NmtCommand::kStop:
      set_nmt_state(NmtState::kStopped, now);
      return;
    case canopen::NmtCommand::kEnterPreOperational:
      set_nmt_state(NmtState::kPreOperational, now);
      return;
    case canopen::NmtCommand::kResetNode:
      reset_application();
      reset_communication();
      send_boot_up(now);
      nmt_state_ = NmtState::kPreOperational;
      return;
    case canopen::NmtCommand::kResetCommunication:
      reset_communication();
      send_boot_up(now);
      nmt_state_ = NmtState::kPreOperational;
      return;
  }
}

void SimulatedDrive::set_nmt_state(NmtState state, SimTime now) {
  if (nmt_state_ == state) return;
  nmt_state_ = state;
  if (state == NmtState::kOperational) {
    // Entering operational publishes the event-driven TPDOs once, so the master has a state.
    last_sent_statusword_.reset();
    after_change(now);
  }
}

void SimulatedDrive::handle_sdo(const can::CanFrame& frame, SimTime now) {
  const auto request = canopen::parse_sdo_request(frame);
  if (!request) return;
  auto abort = [&](std::uint32_t code) {
    emit(canopen::make_sdo_server_abort(node_id_, request->index, request->subindex, code));
  };
  const auto injected = sdo_aborts_.find({request->index, request->subindex});
  switch (request->kind) {
    case canopen::SdoRequest::Kind::kUpload: {
      if (injected != sdo_aborts_.end()) return abort(injected->second);
      const Access access = read_object(request->index, request->subindex);
      if (access.abort_code != 0) return abort(access.abort_code);
      emit(canopen::make_sdo_upload_response(node_id_, request->index, request->subindex,
                                             access.value, access.size_bytes));
      return;
    }
    case canopen::SdoRequest::Kind::kDownloadExpedited: {
      if (injected != sdo_aborts_.end()) return abort(injected->second);
      const std::uint32_t code = write_object(request->index, request->subindex, request->value,
                                              request->size_bytes, request->size_indicated, now);
      if (code != 0) return abort(code);
      emit(canopen::make_sdo_download_ack(node_id_, request->index, request->subindex));
      return;
    }
    case canopen::SdoRequest::Kind::kAbort:
      return;  // nothing in progress: every transfer here is a single expedited exchange
    case canopen::SdoRequest::Kind::kDownloadSegmented:
    case canopen::SdoRequest::Kind::kUnsupported:
      return abort(abort_code::kUnknownCommand);
  }
}

void SimulatedDrive::handle_rpdo1(const can::CanFrame& frame, SimTime now) {
  const std::vector<canopen::PdoMappingEntry> mapping = rpdo1_mapping();
  std::size_t needed = 0;
  for (const auto& entry : mapping) needed += entry.bit_length / 8;
  if (frame.dlc < needed) {
    // CiA 301: a too short RPDO is not processed; the device reports it.
    if (nmt_state_ != NmtState::kStopped) {
      emit(canopen::make_emcy({node_id_, 0x8210, error_register_, {}}));
    }
    return;
  }
  std::size_t offset = 0;
  std::optional<std::uint16_t> new_controlword;
  for (const auto& entry : mapping) {
    const std::size_t size = entry.bit_length / 8;
    std::uint32_t value = 0;
    for (std::size_t i = 0; i < size; ++i) {
      value |= static_cast<std::uint32_t>(frame.data[offset + i]) << (8 * i);
    }
    offset += size;
    // The controlword is applied last so that a target in the same PDO is already in place.
    if (entry.index == od::kControlword) {
      new_controlword = static_cast<std::uint16_t>(value);
    } else {
      write_object(entry.index, entry.subindex, value, static_cast<std::uint8_t>(size), true, now);
    }
  }
  if (new_controlword) apply_controlword(*new_controlword, now);
}

SimulatedDrive::Access SimulatedDrive::read_object(std::uint16_t index,
                                                   std::uint8_t subindex) const {
  auto value = [](std::uint32_t v, std::uint8_t size) {
    return Access{v & mask_for(size), size, 0};
  };
  auto only_sub0 = [&](std::uint32_t v, std::uint8_t size) {
    return subindex == 0 ? value(v, size) : Access{0, 0, abort_code::kSubIndexDoesNotExist};
  };
  switch (index) {
    case od::kDeviceType:
      return only_sub0(kDeviceType, 4);
    case od::kErrorRegister:
      return only_sub0(error_register_, 1);
    case od::kHeartbeatProducerTime:
      return only_sub0(heartbeat_ms_, 2);
    case od::kConsumerHeartbeatTime:
      if (subindex == 0) return value(1, 1);  // one consumer entry
      if (subindex == 1) return value(consumer_heartbeat_, 4);
      return {0, 0, abort_code::kSubIndexDoesNotExist};
    case od::kIdentity:
      switch (subindex) {
        case 0:
          return value(4, 1);
        case 1:
          return value(0, 4);  // vendor id: none assigned to a simulator
        case 2:
          return value(kProductCode, 4);
        case 3:
          return value(kRevision, 4);
        case 4:
          return value(node_id_, 4);
        default:
          return {0, 0, abort_code::kSubIndexDoesNotExist};
      }
    case od::kRpdo1Communication:
      switch (subindex) {
        case 0:
          return value(2, 1);
        case 1:
          return value(rpdo_cob_, 4);
        case 2:
          return value(rpdo_type_, 1);
        default:
          return {0, 0, abort_code::kSubIndexDoesNotExist};
      }
    case od::kTpdo1Communication:
      switch (subindex) {
        case 0:
          return value(5, 1);
        case 1:
          return value(tpdo_cob_, 4);
        case 2:
          return value(tpdo_type_, 1);
        case 3:
          return value(tpdo_inhibit_100us_, 2);
        case 5:
          return value(tpdo_event_timer_ms_, 2);
        default:
          return {0, 0, abort_code::kSubIndexDoesNotExist};
      }
    case od::kRpdo1Mapping:
      if (subindex == 0) return value(rpdo_map_count_, 1);
      if (subindex <= 8) return value(rpdo_entries_[subindex - 1], 4);
      return {0, 0, abort_code::kSubIndexDoesNotExist};
    case od::kTpdo1Mapping:
      if (subindex == 0) return value(tpdo_map_count_, 1);
      if (subindex <= 8) return value(tpdo_entries_[subindex - 1], 4);
      return {0, 0, abort_code::kSubIndexDoesNotExist};
    case od::kErrorCode:
      return only_sub0(error_code_, 2);
    case od::kControlword:
      return only_sub0(controlword_, 2);
    case od::kStatusword:
      return only_sub0(statusword(), 2);
    case od::kModesOfOperation:
      return only_sub0(static_cast<std::uint8_t>(mode_), 1);
    case od::kModesOfOperationDisplay:
      return only_sub0(static_cast<std::uint8_t>(mode_), 1);
    case od::kVelocityActualValue:
      return only_sub0(
          static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(actual_velocity_))), 4);
    case od::kTargetVelocity:
      return only_sub0(static_cast<std::uint32_t>(target_velocity_), 4);
    case od::kProfileAcceleration:
      return only_sub0(profile_acceleration_, 4);
    case od::kProfileDeceleration:
      return only_sub0(profile_deceleration_, 4);
    case od::kQuickStopDeceleration:
      return only_sub0(quick_stop_deceleration_, 4);
    default:
      return {0, 0, abort_code::kObjectDoesNotExist};
  }
}

std::uint32_t SimulatedDrive::write_object(std::uint16_t index, std::uint8_t subindex,
                                           std::uint32_t value, std::uint8_t size_bytes,
                                           bool size_indicated, SimTime now) {
  const Access existing = read_object(index, subindex);
  if (existing.abort_code != 0) return existing.abort_code;
  if (size_indicated && size_bytes != existing.size_bytes) {
    return size_bytes > existing.size_bytes ? abort_code::kLengthTooHigh
                                            : abort_code::kLengthTooLow;
  }
  value &= mask_for(existing.size_bytes);

  auto write_mapping = [&](bool receive, std::uint32_t cob, std::uint8_t& count,
                           std::array<std::uint32_t, 8>& entries) -> std::uint32_t {
    // CiA 301: the mapping may only change while the PDO is invalid, entries only while the
    // number of mapped objects is 0.
    if ((cob & canopen::kPdoInvalidBit) == 0) return abort_code::kCannotStoreDeviceState;
    if (subindex == 0) {
      if (value > 8) return abort_code::kPdoLengthExceeded;
      unsigned bits = 0;
      for (std::uint32_t i = 0; i < value; ++i) {
        const auto entry = canopen::PdoMappingEntry::decode(entries[i]);
        if (mappable_bits(entry.index, receive) != entry.bit_length || entry.subindex != 0) {
          return abort_code::kNotMappable;
        }
        bits += entry.bit_length;
      }
      if (bits > 64) return abort_code::kPdoLengthExceeded;
      count = static_cast<std::uint8_t>(value);
      return 0;
    }
    if (count != 0) return abort_code::kCannotStoreDeviceState;
    const auto entry = canopen::PdoMappingEntry::decode(value);
    if (mappable_bits(entry.index, receive) != entry.bit_length || entry.subindex != 0) {
      return abort_code::kNotMappable;
    }
    entries[subindex - 1] = value;
    return 0;
  };
  auto write_cob = [&](std::uint32_t& cob) -> std::uint32_t {
    if ((value & 0x1FFFFFFF) > 0x7FF) return abort_code::kInvalidValue;  // 11-bit only
    const bool valid_now = (cob & canopen::kPdoInvalidBit) == 0;
    const bool valid_next = (value & canopen::kPdoInvalidBit) == 0;
    if (valid_now && valid_next && (value & 0x7FF) != (cob & 0x7FF)) {
      return abort_code::kInvalidValue;  // the id of a valid PDO cannot change
    }
    cob = value;
    return 0;
  };
  auto write_positive = [&](std::uint32_t& field) -> std::uint32_t {
    if (value == 0) return abort_code::kInvalidValue;
    field = value;
    return 0;
  };

  switch (index) {
    case od::kHeartbeatProducerTime:
      heartbeat_ms_ = static_cast<std::uint16_t>(value);
      return 0;
    case od::kConsumerHeartbeatTime:
      if (subindex != 1) return abort_code::kReadOnly;
      if (!canopen::ConsumerHeartbeatEntry::decode(value)) return abort_code::kInvalidValue;
      consumer_heartbeat_ = value;
      // CiA 301: monitoring (re)starts with the next heartbeat received.
      consumer_last_seen_.reset();
      consumer_error_ = false;
      return 0;
    case od::kRpdo1Communication:
      if (subindex == 1) return write_cob(rpdo_cob_);
      if (subindex == 2) {
        if (value > 240 && value < 254) return abort_code::kInvalidValue;
        rpdo_type_ = static_cast<std::uint8_t>(value);
        return 0;
      }
      return abort_code::kReadOnly;
    case od::kTpdo1Communication:
      switch (subindex) {
        case 1:
          return write_cob(tpdo_cob_);
        case 2:
          if (value > 240 && value < 252) return abort_code::kInvalidValue;
          tpdo_type_ = static_cast<std::uint8_t>(value);
          return 0;
        case 3:
          if (tpdo1_valid()) return abort_code::kCannotStoreDeviceState;
          tpdo_inhibit_100us_ = static_cast<std::uint16_t>(value);
          return 0;
        case 5:
          tpdo_event_timer_ms_ = static_cast<std::uint16_t>(value);
          return 0;
        default:
          return abort_code::kReadOnly;
      }
    case od::kRpdo1Mapping:
      return write_mapping(true, rpdo_cob_, rpdo_map_count_, rpdo_entries_);
    case od::kTpdo1Mapping:
      return write_mapping(false, tpdo_cob_, tpdo_map_count_, tpdo_entries_);
    case od::kControlword:
      apply_controlword(static_cast<std::uint16_t>(value), now);
      return 0;
    case od::kModesOfOperation: {
      const auto mode = static_cast<std::int8_t>(value);
      if (mode != canopen::kModeProfileVelocity) return abort_code::kInvalidValue;
      mode_ = mode;
      return 0;
    }
    case od::kTargetVelocity:
      target_velocity_ = static_cast<std::int32_t>(value);
      return 0;
    case od::kProfileAcceleration:
      return write_positive(profile_acceleration_);
    case od::kProfileDeceleration:
      return write_positive(profile_deceleration_);
    case od::kQuickStopDeceleration:
      return write_positive(quick_stop_deceleration_);
    default:
      return abort_code::kReadOnly;
  }
}

// ---- CiA 402 state machine ------------------------------------------------------------------

void SimulatedDrive::apply_controlword(std::uint16_t controlword, SimTime now) {
  const std::uint16_t previous = controlword_;
  controlword_ = controlword;
  const bool reset_edge = (controlword & canopen::controlword::kFaultResetBit) != 0 &&
                          (previous & canopen::controlword::kFaultResetBit) == 0;
  if (state_ == Cia402State::kFault) {
    if (reset_edge) {
      error_code_ = 0;
      error_register_ = 0;
      emit(canopen::make_emcy({node_id_, 0x0000, 0, {}}));
      set_state(Cia402State::kSwitchOnDisabled, now);
    }
    return;
  }
  if (state_ == Cia402State::kFaultReactionActive) return;

  // Outside the fault state bit 7 carries no command; the remaining bits do.
  const Cia402Command command =
      canopen::decode_controlword(controlword & ~canopen::controlword::kFaultResetBit);
  switch (state_) {
    case Cia402State::kNotReadyToSwitchOn:
      return;
    case Cia402State::kSwitchOnDisabled:
      if (command == Cia402Command::kShutdown) set_state(Cia402State::kReadyToSwitchOn, now);
      return;
    case Cia402State::kReadyToSwitchOn:
      if (command == Cia402Command::kSwitchOn) set_state(Cia402State::kSwitchedOn, now);
      if (command == Cia402Command::kEnableOperation) {
        set_state(Cia402State::kOperationEnabled, now);  // transitions 3 + 4 at once
      }
      if (command == Cia402Command::kDisableVoltage || command == Cia402Command::kQuickStop) {
        set_state(Cia402State::kSwitchOnDisabled, now);
      }
      return;
    case Cia402State::kSwitchedOn:
      if (command == Cia402Command::kEnableOperation) {
        set_state(Cia402State::kOperationEnabled, now);
      }
      if (command == Cia402Command::kShutdown) set_state(Cia402State::kReadyToSwitchOn, now);
      if (command == Cia402Command::kDisableVoltage || command == Cia402Command::kQuickStop) {
        set_state(Cia402State::kSwitchOnDisabled, now);
      }
      return;
    case Cia402State::kOperationEnabled:
      if (command == Cia402Command::kSwitchOn) set_state(Cia402State::kSwitchedOn, now);
      if (command == Cia402Command::kShutdown) set_state(Cia402State::kReadyToSwitchOn, now);
      if (command == Cia402Command::kDisableVoltage) {
        set_state(Cia402State::kSwitchOnDisabled, now);
      }
      if (command == Cia402Command::kQuickStop) set_state(Cia402State::kQuickStopActive, now);
      return;
    case Cia402State::kQuickStopActive:
      if (command == Cia402Command::kDisableVoltage) {
        set_state(Cia402State::kSwitchOnDisabled, now);
      }
      if (command == Cia402Command::kEnableOperation) {
        set_state(Cia402State::kOperationEnabled, now);  // transition 16
      }
      return;
    case Cia402State::kFaultReactionActive:
    case Cia402State::kFault:
      return;
  }
}

void SimulatedDrive::set_state(Cia402State state, SimTime now) {
  if (state_ == state) return;
  spdlog::debug("sim node {}: {} -> {}", node_id_, canopen::to_string(state_),
                canopen::to_string(state));
  state_ = state;
  // Without power on the motor there is no speed to hold: it coasts, modelled as an instant stop.
  if (state != Cia402State::kOperationEnabled && state != Cia402State::kQuickStopActive &&
      state != Cia402State::kFaultReactionActive) {
    actual_velocity_ = 0.0;
  }
  after_change(now);
}

void SimulatedDrive::inject_emcy(std::uint16_t error_code, SimTime now) {
  if (!powered_) return;
  spdlog::info("sim node {}: injected EMCY 0x{:04X} ({})", node_id_, error_code,
               canopen::emcy_error_description(error_code));
  enter_fault(error_code, now);
}

void SimulatedDrive::enter_fault(std::uint16_t error_code, SimTime now) {
  error_code_ = error_code;
  error_register_ = error_register_for(error_code);
  if (nmt_state_ != NmtState::kStopped) {
    emit(canopen::make_emcy({node_id_, error_code, error_register_, {}}));
  }
  if (state_ != Cia402State::kFault) set_state(Cia402State::kFaultReactionActive, now);
}

void SimulatedDrive::on_consumed_heartbeat(SimTime now) {
  consumer_last_seen_ = now;
  if (!consumer_error_) return;
  consumer_error_ = false;
  // A fault is cleared by the master's fault reset (which sends the EMCY 0x0000 then); a
  // heartbeat event that did not fault the drive disappears with the producer's return.
  if (state_ != Cia402State::kFault && state_ != Cia402State::kFaultReactionActive &&
      nmt_state_ != NmtState::kStopped) {
    emit(canopen::make_emcy({node_id_, 0x0000, error_register_, {}}));
  }
}

void SimulatedDrive::on_heartbeat_event(SimTime now) {
  constexpr std::uint16_t kHeartbeatError = 0x8130;
  ++heartbeat_events_;
  consumer_error_ = true;
  const auto entry = canopen::ConsumerHeartbeatEntry::decode(consumer_heartbeat_);
  spdlog::warn("sim node {}: no heartbeat from node {} for {} ms", node_id_,
               entry ? entry->producer_node_id : 0, entry ? entry->timeout_ms : 0);
  if (state_ == Cia402State::kOperationEnabled || state_ == Cia402State::kQuickStopActive) {
    enter_fault(kHeartbeatError, now);
    return;
  }
  if (nmt_state_ != NmtState::kStopped) {
    emit(canopen::make_emcy(
        {node_id_,
         kHeartbeatError,
         static_cast<std::uint8_t>(error_register_ | error_register_for(kHeartbeatError)),
         {}}));
  }
}

void SimulatedDrive::inject_sdo_abort(std::uint16_t index, std::uint8_t subindex,
                                      std::uint32_t abort_code) {
  sdo_aborts_[{index, subindex}] = abort_code;
}

void SimulatedDrive::tick(SimTime now) {
  if (!powered_) return;
  const double dt_s = last_tick_ ? std::chrono::duration<double>(now - *last_tick_).count() : 0.0;
  last_tick_ = now;

  if (const auto entry = canopen::ConsumerHeartbeatEntry::decode(consumer_heartbeat_);
      entry && entry->in_use() && consumer_last_seen_ &&
      now - *consumer_last_seen_ > std::chrono::milliseconds(entry->timeout_ms)) {
    consumer_last_seen_.reset();  // one event per silence; the next heartbeat re-arms
    on_heartbeat_event(now);
  }

  // Velocity ramp of profile velocity mode.
  double goal = 0.0;
  double rate = 0.0;
  bool ramping = false;
  if (state_ == Cia402State::kOperationEnabled && mode_ == canopen::kModeProfileVelocity) {
    const bool halted = (controlword_ & canopen::controlword::kHaltBit) != 0;
    goal = halted ? 0.0 : static_cast<double>(target_velocity_);
    const bool speeding_up = std::abs(goal) > std::abs(actual_velocity_) &&
                             (actual_velocity_ == 0.0 || (goal > 0) == (actual_velocity_ > 0));
    rate = speeding_up ? profile_acceleration_ : profile_deceleration_;
    ramping = true;
  } else if (state_ == Cia402State::kOperationEnabled) {
    actual_velocity_ = 0.0;  // no mode selected: the drive does not move
  } else if (state_ == Cia402State::kQuickStopActive ||
             state_ == Cia402State::kFaultReactionActive) {
    goal = 0.0;
    rate = quick_stop_deceleration_;
    ramping = true;
  }
  if (ramping && dt_s > 0.0) {
    const double step = rate * dt_s;
    const double delta = goal - actual_velocity_;
    actual_velocity_ =
        std::abs(delta) <= step ? goal : actual_velocity_ + std::copysign(step, delta);
  }
  if (state_ == Cia402State::kFaultReactionActive && std::abs(actual_velocity_) < kStandstillRpm) {
    set_state(Cia402State::kFault, now);
  }
  after_change(now);

  if (heartbeat_ms_ != 0 && now - last_heartbeat_ >= std::chrono::milliseconds(heartbeat_ms_)) {
    send_heartbeat(now);
  }
  if (nmt_state_ == NmtState::kOperational && tpdo1_valid() && tpdo_type_ >= 254 &&
      tpdo_event_timer_ms_ != 0 &&
      now - last_tpdo_ >= std::chrono::milliseconds(tpdo_event_timer_ms_)) {
    send_tpdo1(now);
  }
}

}  // namespace relay::sim_drive
