#include "relay/firmata/host_messages.hpp"

#include <stdexcept>

#include "frame_errors.hpp"
#include "seven_bit.hpp"

namespace relay::firmata {
namespace {

using detail::Overloaded;

using HostResult = Expected<HostMessage, DecodeError>;

HostResult malformed_host(const Frame& frame, std::string_view detail) {
  return Unexpected(detail::malformed_frame(frame, detail));
}

HostResult unexpected_host(const Frame& frame) {
  return Unexpected(detail::unexpected_frame(frame));
}

bool board_only_sysex(std::uint8_t id) {
  return id == kAnalogMappingResponse || id == kCapabilityResponse || id == kPinStateResponse;
}

bool host_sysex(std::uint8_t id) {
  switch (id) {
    case kReportFirmware:
    case kCapabilityQuery:
    case kAnalogMappingQuery:
    case kPinStateQuery:
    case kServoConfig:
    case kExtendedAnalog:
    case kSamplingInterval:
    case kStringData:
      return true;
    default:
      return false;
  }
}

HostResult decode_host_sysex(const Frame& frame) {
  const std::uint8_t id = frame.data.front();
  const std::span<const std::uint8_t> payload = std::span(frame.data).subspan(1);
  switch (id) {
    case kReportFirmware:
      if (!payload.empty()) return malformed_host(frame, "firmware query with a payload");
      return HostMessage(FirmwareQuery{});
    case kCapabilityQuery:
      if (!payload.empty()) return malformed_host(frame, "capability query with a payload");
      return HostMessage(CapabilityQuery{});
    case kAnalogMappingQuery:
      if (!payload.empty()) return malformed_host(frame, "analog mapping query with a payload");
      return HostMessage(AnalogMappingQuery{});
    case kPinStateQuery:
      if (payload.size() != 1)
        return malformed_host(frame, "pin state query not of exactly one pin");
      return HostMessage(PinStateQuery{payload[0]});
    case kServoConfig:
      if (payload.size() != 5) {
        return malformed_host(frame, "servo config not of a pin and two 14-bit pulse widths");
      }
      return HostMessage(ServoConfig{payload[0], detail::get_14bit(payload[1], payload[2]),
                                     detail::get_14bit(payload[3], payload[4])});
    case kExtendedAnalog:
      if (payload.size() < 2) return malformed_host(frame, "extended analog without a value");
      if (payload.size() > 5) return malformed_host(frame, "extended analog value beyond 28 bits");
      return HostMessage(
          ExtendedAnalogWrite{payload[0], detail::get_7bit_groups(payload.subspan(1))});
    case kSamplingInterval:
      if (payload.size() != 2) return malformed_host(frame, "sampling interval not of 2 bytes");
      return HostMessage(SamplingInterval{detail::get_14bit(payload[0], payload[1])});
    case kStringData: {
      StringData text;
      const std::string_view problem = detail::get_string_data(payload, text.text);
      if (!problem.empty()) return malformed_host(frame, problem);
      return HostMessage(std::move(text));
    }
    default:
      if (board_only_sysex(id)) return unexpected_host(frame);
      return HostMessage(UnknownSysex{id, Bytes(payload.begin(), payload.end())});
  }
}

}  // namespace

HostMessage analog_write(std::uint8_t pin, std::uint32_t value) {
  if (pin <= kMaxAnalogMessagePin && value <= kMax14Bit) {
    return AnalogWrite{pin, static_cast<std::uint16_t>(value)};
  }
  return ExtendedAnalogWrite{pin, value};
}

Expected<HostMessage, DecodeError> decode_host_message(const Frame& frame) {
  if (!detail::all_data_bytes(frame.data)) {
    return malformed_host(frame, "a data byte with the top bit set");
  }
  if (frame.command == kStartSysex) {
    if (frame.data.empty()) {
      return Unexpected(DecodeError{DecodeErrorCode::kEmptySysex, kStartSysex, kNoSysexId, 0, {}});
    }
    return decode_host_sysex(frame);
  }
  if (frame.command < 0x80) return malformed_host(frame, "a data byte where a command belongs");
  const std::uint8_t low = frame.command & 0x0F;
  const std::size_t size = frame.data.size();
  if (frame.command < 0xF0) {
    switch (frame.command & 0xF0) {
      case kAnalogMessage:
        if (size != 2) return malformed_host(frame, "not 2 data bytes");
        return HostMessage(AnalogWrite{low, detail::get_14bit(frame.data[0], frame.data[1])});
      case kDigitalMessage:
        if (size != 2) return malformed_host(frame, "not 2 data bytes");
        if (frame.data[1] > 1) return malformed_host(frame, "port levels beyond its 8 pins");
        return HostMessage(
            DigitalWrite{low, static_cast<std::uint8_t>(frame.data[0] | (frame.data[1] << 7))});
      case kReportAnalog:
        if (size != 1) return malformed_host(frame, "not 1 data byte");
        return HostMessage(ReportAnalog{low, frame.data[0] != 0});
      case kReportDigital:
        if (size != 1) return malformed_host(frame, "not 1 data byte");
        return HostMessage(ReportDigital{low, frame.data[0] != 0});
      default:
        break;
    }
  } else {
    switch (frame.command) {
      case kSetPinMode:
        if (size != 2) return malformed_host(frame, "not 2 data bytes");
        return HostMessage(SetPinMode{frame.data[0], static_cast<PinMode>(frame.data[1])});
      case kSetDigitalPinValue:
        if (size != 2) return malformed_host(frame, "not 2 data bytes");
        if (frame.data[1] > 1) return malformed_host(frame, "pin value other than 0 or 1");
        return HostMessage(SetDigitalPinValue{frame.data[0], frame.data[1] == 1});
      case kReportVersion:
        if (size != 0) return unexpected_host(frame);  // the board's reply, major and minor
        return HostMessage(ReportVersionQuery{});
      case kSystemReset:
        if (size != 0) return malformed_host(frame, "system reset with data");
        return HostMessage(SystemReset{});
      default:
        break;
    }
  }
  return Unexpected(
      DecodeError{DecodeErrorCode::kUnknownCommand, frame.command, kNoSysexId, size, {}});
}

bool is_encodable(const HostMessage& message) {
  return std::visit(Overloaded{
                        [](const ReportVersionQuery&) { return true; },
                        [](const FirmwareQuery&) { return true; },
                        [](const CapabilityQuery&) { return true; },
                        [](const AnalogMappingQuery&) { return true; },
                        [](const PinStateQuery& m) { return detail::is_data_byte(m.pin); },
                        [](const SetPinMode& m) {
                          return detail::is_data_byte(m.pin) &&
                                 detail::is_data_byte(static_cast<std::uint8_t>(m.mode));
                        },
                        [](const SetDigitalPinValue& m) { return detail::is_data_byte(m.pin); },
                        [](const DigitalWrite& m) { return m.port <= 15; },
                        [](const ServoConfig& m) {
                          return detail::is_data_byte(m.pin) && m.min_pulse_us <= kMax14Bit &&
                                 m.max_pulse_us <= kMax14Bit;
                        },
                        [](const AnalogWrite& m) {
                          return m.pin <= kMaxAnalogMessagePin && m.value <= kMax14Bit;
                        },
                        [](const ExtendedAnalogWrite& m) {
                          return detail::is_data_byte(m.pin) && m.value < (1U << 28);
                        },
                        [](const ReportAnalog& m) { return m.channel <= 15; },
                        [](const ReportDigital& m) { return m.port <= 15; },
                        [](const SamplingInterval& m) { return m.interval_ms <= kMax14Bit; },
                        [](const SystemReset&) { return true; },
                        [](const StringData&) { return true; },
                        [](const UnknownSysex& m) {
                          return detail::is_data_byte(m.id) && !host_sysex(m.id) &&
                                 !board_only_sysex(m.id) && detail::all_data_bytes(m.payload);
                        },
                    },
                    message);
}

Bytes encode_host_message(const HostMessage& message) {
  if (!is_encodable(message)) {
    throw std::invalid_argument("firmata: cannot encode " + describe(message) +
                                ": a field is out of its range");
  }
  Bytes out;
  const auto empty_sysex = [&out](std::uint8_t id) { out = {kStartSysex, id, kEndSysex}; };
  std::visit(Overloaded{
                 [&](const ReportVersionQuery&) { out = {kReportVersion}; },
                 [&](const FirmwareQuery&) { empty_sysex(kReportFirmware); },
                 [&](const CapabilityQuery&) { empty_sysex(kCapabilityQuery); },
                 [&](const AnalogMappingQuery&) { empty_sysex(kAnalogMappingQuery); },
                 [&](const PinStateQuery& m) {
                   out = {kStartSysex, kPinStateQuery, m.pin, kEndSysex};
                 },
                 [&](const SetPinMode& m) {
                   out = {kSetPinMode, m.pin, static_cast<std::uint8_t>(m.mode)};
                 },
                 [&](const SetDigitalPinValue& m) {
                   out = {kSetDigitalPinValue, m.pin, static_cast<std::uint8_t>(m.high ? 1 : 0)};
                 },
                 [&](const DigitalWrite& m) {
                   out.push_back(static_cast<std::uint8_t>(kDigitalMessage | m.port));
                   detail::put_14bit(out, m.levels);
                 },
                 [&](const ServoConfig& m) {
                   detail::put_sysex(out, kServoConfig);
                   out.push_back(m.pin);
                   detail::put_14bit(out, m.min_pulse_us);
                   detail::put_14bit(out, m.max_pulse_us);
                   out.push_back(kEndSysex);
                 },
                 [&](const AnalogWrite& m) {
                   out.push_back(static_cast<std::uint8_t>(kAnalogMessage | m.pin));
                   detail::put_14bit(out, m.value);
                 },
                 [&](const ExtendedAnalogWrite& m) {
                   detail::put_sysex(out, kExtendedAnalog);
                   out.push_back(m.pin);
                   // Two groups at least, as servos.md shows it; StandardFirmata reads up to three.
                   detail::put_7bit_groups(out, m.value, 2);
                   out.push_back(kEndSysex);
                 },
                 [&](const ReportAnalog& m) {
                   out = {static_cast<std::uint8_t>(kReportAnalog | m.channel),
                          static_cast<std::uint8_t>(m.enable ? 1 : 0)};
                 },
                 [&](const ReportDigital& m) {
                   out = {static_cast<std::uint8_t>(kReportDigital | m.port),
                          static_cast<std::uint8_t>(m.enable ? 1 : 0)};
                 },
                 [&](const SamplingInterval& m) {
                   detail::put_sysex(out, kSamplingInterval);
                   detail::put_14bit(out, m.interval_ms);
                   out.push_back(kEndSysex);
                 },
                 [&](const SystemReset&) { out = {kSystemReset}; },
                 [&](const StringData& m) {
                   detail::put_sysex(out, kStringData);
                   detail::put_text(out, m.text);
                   out.push_back(kEndSysex);
                 },
                 [&](const UnknownSysex& m) { detail::put_whole_sysex(out, m.id, m.payload); },
             },
             message);
  return out;
}

std::string describe(const HostMessage& message) {
  const auto pin_text = [](std::uint8_t pin) { return "pin " + std::to_string(pin); };
  return std::visit(
      Overloaded{
          [](const ReportVersionQuery&) { return std::string("REPORT_VERSION query"); },
          [](const FirmwareQuery&) { return std::string("REPORT_FIRMWARE query"); },
          [](const CapabilityQuery&) { return std::string("CAPABILITY_QUERY"); },
          [](const AnalogMappingQuery&) { return std::string("ANALOG_MAPPING_QUERY"); },
          [&](const PinStateQuery& m) { return "PIN_STATE_QUERY " + pin_text(m.pin); },
          [&](const SetPinMode& m) {
            return "SET_PIN_MODE " + pin_text(m.pin) + " " + to_string(m.mode);
          },
          [&](const SetDigitalPinValue& m) {
            return "SET_DIGITAL_PIN_VALUE " + pin_text(m.pin) + (m.high ? " HIGH" : " LOW");
          },
          [](const DigitalWrite& m) {
            return "DIGITAL_MESSAGE port " + std::to_string(m.port) + " levels " +
                   std::to_string(m.levels);
          },
          [&](const ServoConfig& m) {
            return "SERVO_CONFIG " + pin_text(m.pin) + " " + std::to_string(m.min_pulse_us) + ".." +
                   std::to_string(m.max_pulse_us) + " us";
          },
          [&](const AnalogWrite& m) {
            return "ANALOG_MESSAGE " + pin_text(m.pin) + " value " + std::to_string(m.value);
          },
          [&](const ExtendedAnalogWrite& m) {
            return "EXTENDED_ANALOG " + pin_text(m.pin) + " value " + std::to_string(m.value);
          },
          [](const ReportAnalog& m) {
            return "REPORT_ANALOG channel " + std::to_string(m.channel) +
                   (m.enable ? " on" : " off");
          },
          [](const ReportDigital& m) {
            return "REPORT_DIGITAL port " + std::to_string(m.port) + (m.enable ? " on" : " off");
          },
          [](const SamplingInterval& m) {
            return "SAMPLING_INTERVAL " + std::to_string(m.interval_ms) + " ms";
          },
          [](const SystemReset&) { return std::string("SYSTEM_RESET"); },
          [](const StringData& m) { return "STRING_DATA \"" + m.text + "\""; },
          [](const UnknownSysex& m) {
            return sysex_name(m.id) + " with " + std::to_string(m.payload.size()) +
                   " payload bytes";
          },
      },
      message);
}

}  // namespace relay::firmata
