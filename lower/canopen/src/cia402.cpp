#include "relay/canopen/cia402.hpp"

namespace relay::canopen {

Cia402Command decode_controlword(std::uint16_t controlword) {
  if ((controlword & controlword::kFaultResetBit) != 0) return Cia402Command::kFaultReset;
  // Order matters: the table's masks overlap, the more specific patterns come first.
  if ((controlword & 0x0F) == 0x0F) return Cia402Command::kEnableOperation;
  if ((controlword & 0x0F) == 0x07) return Cia402Command::kSwitchOn;
  if ((controlword & 0x07) == 0x06) return Cia402Command::kShutdown;
  if ((controlword & 0x02) == 0x00) return Cia402Command::kDisableVoltage;
  if ((controlword & 0x06) == 0x02) return Cia402Command::kQuickStop;
  return Cia402Command::kNone;
}

std::optional<Cia402State> decode_statusword(std::uint16_t statusword) {
  const std::uint16_t low = statusword & 0x4F;
  const std::uint16_t with_quick_stop = statusword & 0x6F;
  if (low == 0x00) return Cia402State::kNotReadyToSwitchOn;
  if (low == 0x40) return Cia402State::kSwitchOnDisabled;
  if (with_quick_stop == 0x21) return Cia402State::kReadyToSwitchOn;
  if (with_quick_stop == 0x23) return Cia402State::kSwitchedOn;
  if (with_quick_stop == 0x27) return Cia402State::kOperationEnabled;
  if (with_quick_stop == 0x07) return Cia402State::kQuickStopActive;
  if (low == 0x0F) return Cia402State::kFaultReactionActive;
  if (low == 0x08) return Cia402State::kFault;
  return std::nullopt;
}

std::uint16_t statusword_bits(Cia402State state) {
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      return 0x0000;
    case Cia402State::kSwitchOnDisabled:
      return 0x0040;
    case Cia402State::kReadyToSwitchOn:
      return 0x0021;
    case Cia402State::kSwitchedOn:
      return 0x0023;
    case Cia402State::kOperationEnabled:
      return 0x0027;
    case Cia402State::kQuickStopActive:
      return 0x0007;
    case Cia402State::kFaultReactionActive:
      return 0x000F;
    case Cia402State::kFault:
      return 0x0008;
  }
  return 0x0000;
}

std::string_view to_string(Cia402State state) {
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case Cia402State::kSwitchOnDisabled:
      return "switch on disabled";
    case Cia402State::kReadyToSwitchOn:
      return "ready to switch on";
    case Cia402State::kSwitchedOn:
      return "switched on";
    case Cia402State::kOperationEnabled:
      return "operation enabled";
    case Cia402State::kQuickStopActive:
      return "quick stop active";
    case Cia402State::kFaultReactionActive:
      return "fault reaction active";
    case Cia402State::kFault:
      return "fault";
  }
  return "unknown state";
}

std::string_view to_string(Cia402Command command) {
  switch (command) {
    case Cia402Command::kNone:
      return "none";
    case Cia402Command::kShutdown:
      return "shutdown";
    case Cia402Command::kSwitchOn:
      return "switch on";
    case Cia402Command::kEnableOperation:
      return "enable operation";
    case Cia402Command::kDisableVoltage:
      return "disable voltage";
    case Cia402Command::kQuickStop:
      return "quick stop";
    case Cia402Command::kFaultReset:
      return "fault reset";
  }
  return "unknown command";
}

}  // namespace relay::canopen
