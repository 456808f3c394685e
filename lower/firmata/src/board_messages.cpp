#include "relay/firmata/board_messages.hpp"

#include <algorithm>
#include <stdexcept>

#include "frame_errors.hpp"
#include "seven_bit.hpp"

namespace relay::firmata {
namespace {

using detail::Overloaded;

using BoardResult = Expected<BoardMessage, DecodeError>;

BoardResult malformed_board(const Frame& frame, std::string_view detail) {
  return Unexpected(detail::malformed_frame(frame, detail));
}

BoardResult unexpected_board(const Frame& frame) {
  return Unexpected(detail::unexpected_frame(frame));
}

// Sysex ids only a host sends: from a board they are a fault, not an unknown feature.
bool host_only_sysex(std::uint8_t id) {
  switch (id) {
    case kAnalogMappingQuery:
    case kCapabilityQuery:
    case kPinStateQuery:
    case kExtendedAnalog:
    case kServoConfig:
    case kSamplingInterval:
      return true;
    default:
      return false;
  }
}

bool board_sysex(std::uint8_t id) {
  switch (id) {
    case kReportFirmware:
    case kCapabilityResponse:
    case kAnalogMappingResponse:
    case kPinStateResponse:
    case kStringData:
      return true;
    default:
      return false;
  }
}

BoardResult decode_capabilities(const Frame& frame, std::span<const std::uint8_t> payload) {
  CapabilityResponse response;
  PinCapability pin;
  std::size_t i = 0;
  while (i < payload.size()) {
    const std::uint8_t mode = payload[i++];
    if (mode == kCapabilityPinEnd) {
      response.pins.push_back(std::move(pin));
      pin = PinCapability{};
      continue;
    }
    if (i == payload.size()) return malformed_board(frame, "a pin mode without its resolution");
    pin.modes.push_back(ModeResolution{static_cast<PinMode>(mode), payload[i++]});
  }
  if (!pin.modes.empty())
    return malformed_board(frame, "the last pin's modes are not ended by 0x7f");
  return BoardMessage(std::move(response));
}

BoardResult decode_pin_state(const Frame& frame, std::span<const std::uint8_t> payload) {
  if (payload.empty()) return malformed_board(frame, "pin state response without a pin");
  PinStateResponse response;
  response.pin = payload[0];
  if (payload.size() == 1) return BoardMessage(response);  // the board has no such pin
  if (payload.size() == 2) return malformed_board(frame, "pin state response without a state");
  if (payload.size() > 6) return malformed_board(frame, "pin state beyond 28 bits");
  response.mode = static_cast<PinMode>(payload[1]);
  response.state = detail::get_7bit_groups(payload.subspan(2));
  return BoardMessage(response);
}

BoardResult decode_board_sysex(const Frame& frame) {
  const std::uint8_t id = frame.data.front();
  const std::span<const std::uint8_t> payload = std::span(frame.data).subspan(1);
  switch (id) {
    case kReportFirmware: {
      if (payload.size() < 2) return malformed_board(frame, "firmware reply without its version");
      FirmwareReport report{payload[0], payload[1], {}};
      switch (detail::get_text(payload.subspan(2), report.name)) {
        case detail::TextError::kHalfPair:
          return malformed_board(frame, "firmware name ends in half a 7-bit pair");
        case detail::TextError::kBeyondByte:
          return malformed_board(frame, "firmware name character beyond 8 bits");
        case detail::TextError::kNone:
          break;
      }
      return BoardMessage(std::move(report));
    }
    case kCapabilityResponse:
      return decode_capabilities(frame, payload);
    case kAnalogMappingResponse:
      return BoardMessage(AnalogMappingResponse{Bytes(payload.begin(), payload.end())});
    case kPinStateResponse:
      return decode_pin_state(frame, payload);
    case kStringData: {
      StringData text;
      const std::string_view problem = detail::get_string_data(payload, text.text);
      if (!problem.empty()) return malformed_board(frame, problem);
      return BoardMessage(std::move(text));
    }
    default:
      if (host_only_sysex(id)) return unexpected_board(frame);
      return BoardMessage(UnknownSysex{id, Bytes(payload.begin(), payload.end())});
  }
}

}  // namespace

bool PinCapability::supports(PinMode mode) const {
  return std::any_of(modes.begin(), modes.end(),
                     [mode](const ModeResolution& entry) { return entry.mode == mode; });
}

bool CapabilityResponse::supports(std::uint8_t pin, PinMode mode) const {
  return pin < pins.size() && pins[pin].supports(mode);
}

std::optional<std::uint8_t> AnalogMappingResponse::channel_of_pin(std::uint8_t pin) const {
  if (pin >= channels.size() || channels[pin] == kNoAnalogChannel) return std::nullopt;
  return channels[pin];
}

std::optional<std::uint8_t> AnalogMappingResponse::pin_of_channel(std::uint8_t channel) const {
  if (channel == kNoAnalogChannel) return std::nullopt;
  const auto found = std::find(channels.begin(), channels.end(), channel);
  if (found == channels.end()) return std::nullopt;
  return static_cast<std::uint8_t>(found - channels.begin());
}

Expected<BoardMessage, DecodeError> decode_board_message(const Frame& frame) {
  if (!detail::all_data_bytes(frame.data)) {
    return malformed_board(frame, "a data byte with the top bit set");
  }
  if (frame.command == kStartSysex) {
    if (frame.data.empty()) {
      return Unexpected(DecodeError{DecodeErrorCode::kEmptySysex, kStartSysex, kNoSysexId, 0, {}});
    }
    return decode_board_sysex(frame);
  }
  if (frame.command < 0x80) return malformed_board(frame, "a data byte where a command belongs");
  const std::uint8_t low = frame.command & 0x0F;
  if (frame.command < 0xF0) {
    switch (frame.command & 0xF0) {
      case kAnalogMessage:
        if (frame.data.size() != 2) return malformed_board(frame, "not 2 data bytes");
        return BoardMessage(AnalogReport{low, detail::get_14bit(frame.data[0], frame.data[1])});
      case kDigitalMessage:
        if (frame.data.size() != 2) return malformed_board(frame, "not 2 data bytes");
        if (frame.data[1] > 1) return malformed_board(frame, "port levels beyond its 8 pins");
        return BoardMessage(
            DigitalReport{low, static_cast<std::uint8_t>(frame.data[0] | (frame.data[1] << 7))});
      case kReportAnalog:
      case kReportDigital:
        return unexpected_board(frame);
      default:
        break;
    }
  } else {
    switch (frame.command) {
      case kReportVersion:
        if (frame.data.size() != 2) return malformed_board(frame, "not 2 data bytes");
        return BoardMessage(ProtocolVersion{frame.data[0], frame.data[1]});
      case kSetPinMode:
      case kSetDigitalPinValue:
      case kSystemReset:
        return unexpected_board(frame);
      default:
        break;
    }
  }
  return Unexpected(DecodeError{
      DecodeErrorCode::kUnknownCommand, frame.command, kNoSysexId, frame.data.size(), {}});
}

bool is_encodable(const BoardMessage& message) {
  return std::visit(
      Overloaded{
          [](const ProtocolVersion& m) {
            return detail::is_data_byte(m.major) && detail::is_data_byte(m.minor);
          },
          [](const FirmwareReport& m) {
            return detail::is_data_byte(m.major) && detail::is_data_byte(m.minor);
          },
          [](const CapabilityResponse& m) {
            for (const PinCapability& pin : m.pins) {
              for (const ModeResolution& entry : pin.modes) {
                const auto mode = static_cast<std::uint8_t>(entry.mode);
                if (mode >= kCapabilityPinEnd || !detail::is_data_byte(entry.resolution))
                  return false;
              }
            }
            return true;
          },
          [](const AnalogMappingResponse& m) {
            return std::all_of(m.channels.begin(), m.channels.end(),
                               [](std::uint8_t c) { return detail::is_data_byte(c); });
          },
          [](const AnalogReport& m) {
            return m.channel <= kMaxAnalogMessagePin && m.value <= kMax14Bit;
          },
          [](const DigitalReport& m) { return m.port <= 15; },
          [](const PinStateResponse& m) {
            if (!detail::is_data_byte(m.pin)) return false;
            if (!m.mode) return m.state == 0;
            return detail::is_data_byte(static_cast<std::uint8_t>(*m.mode)) && m.state < (1U << 28);
          },
          [](const StringData&) { return true; },
          [](const UnknownSysex& m) {
            return detail::is_data_byte(m.id) && !board_sysex(m.id) && !host_only_sysex(m.id) &&
                   detail::all_data_bytes(m.payload);
          },
      },
      message);
}

Bytes encode_board_message(const BoardMessage& message) {
  if (!is_encodable(message)) {
    throw std::invalid_argument("firmata: cannot encode " + describe(message) +
                                ": a field is out of its range");
  }
  Bytes out;
  std::visit(Overloaded{
                 [&](const ProtocolVersion& m) {
                   out = {kReportVersion, m.major, m.minor};
                 },
                 [&](const FirmwareReport& m) {
                   detail::put_sysex(out, kReportFirmware);
                   out.push_back(m.major);
                   out.push_back(m.minor);
                   detail::put_text(out, m.name);
                   out.push_back(kEndSysex);
                 },
                 [&](const CapabilityResponse& m) {
                   detail::put_sysex(out, kCapabilityResponse);
                   for (const PinCapability& pin : m.pins) {
                     for (const ModeResolution& entry : pin.modes) {
                       out.push_back(static_cast<std::uint8_t>(entry.mode));
                       out.push_back(entry.resolution);
                     }
                     out.push_back(kCapabilityPinEnd);
                   }
                   out.push_back(kEndSysex);
                 },
                 [&](const AnalogMappingResponse& m) {
                   detail::put_whole_sysex(out, kAnalogMappingResponse, m.channels);
                 },
                 [&](const AnalogReport& m) {
                   out.push_back(static_cast<std::uint8_t>(kAnalogMessage | m.channel));
                   detail::put_14bit(out, m.value);
                 },
                 [&](const DigitalReport& m) {
                   out.push_back(static_cast<std::uint8_t>(kDigitalMessage | m.port));
                   detail::put_14bit(out, m.levels);
                 },
                 [&](const PinStateResponse& m) {
                   detail::put_sysex(out, kPinStateResponse);
                   out.push_back(m.pin);
                   if (m.mode) {
                     out.push_back(static_cast<std::uint8_t>(*m.mode));
                     detail::put_7bit_groups(out, m.state, 1);
                   }
                   out.push_back(kEndSysex);
                 },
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

std::string describe(const BoardMessage& message) {
  return std::visit(
      Overloaded{
          [](const ProtocolVersion& m) {
            return "PROTOCOL_VERSION " + std::to_string(m.major) + "." + std::to_string(m.minor);
          },
          [](const FirmwareReport& m) {
            return "REPORT_FIRMWARE \"" + m.name + "\" " + std::to_string(m.major) + "." +
                   std::to_string(m.minor);
          },
          [](const CapabilityResponse& m) {
            return "CAPABILITY_RESPONSE for " + std::to_string(m.pins.size()) + " pins";
          },
          [](const AnalogMappingResponse& m) {
            return "ANALOG_MAPPING_RESPONSE for " + std::to_string(m.channels.size()) + " pins";
          },
          [](const AnalogReport& m) {
            return "ANALOG_MESSAGE channel " + std::to_string(m.channel) + " value " +
                   std::to_string(m.value);
          },
          [](const DigitalReport& m) {
            return "DIGITAL_MESSAGE port " + std::to_string(m.port) + " levels " +
                   std::to_string(m.levels);
          },
          [](const PinStateResponse& m) {
            if (!m.mode)
              return "PIN_STATE_RESPONSE pin " + std::to_string(m.pin) + " (no such pin)";
            return "PIN_STATE_RESPONSE pin " + std::to_string(m.pin) + " mode " +
                   to_string(*m.mode) + " state " + std::to_string(m.state);
          },
          [](const StringData& m) { return "STRING_DATA \"" + m.text + "\""; },
          [](const UnknownSysex& m) {
            return sysex_name(m.id) + " with " + std::to_string(m.payload.size()) +
                   " payload bytes";
          },
      },
      message);
}

}  // namespace relay::firmata
