#include "relay/firmata/decode_error.hpp"

#include <cstdio>

#include "relay/firmata/protocol.hpp"

namespace relay::firmata {
namespace {

std::string hex(std::uint8_t byte) {
  char text[8];
  std::snprintf(text, sizeof text, "0x%02x", static_cast<unsigned>(byte));
  return text;
}

std::string bytes_text(std::size_t count, const char* what) {
  return std::to_string(count) + " " + what + (count == 1 ? " byte" : " bytes");
}

// "CAPABILITY_RESPONSE (sysex 0x6c)" or "ANALOG_MESSAGE (0xe3)".
std::string subject(const DecodeError& error) {
  if (error.command == kStartSysex) {
    if (error.sysex_id == kNoSysexId) return "sysex without an id";
    return sysex_name(error.sysex_id) + " (sysex " + hex(error.sysex_id) + ")";
  }
  return command_name(error.command) + " (" + hex(error.command) + ")";
}

}  // namespace

std::string_view to_string(DecodeErrorCode code) {
  switch (code) {
    case DecodeErrorCode::kStrayData:
      return "stray data";
    case DecodeErrorCode::kUnknownCommand:
      return "unknown command";
    case DecodeErrorCode::kTruncatedMessage:
      return "truncated message";
    case DecodeErrorCode::kUnterminatedSysex:
      return "unterminated sysex";
    case DecodeErrorCode::kStrayEndSysex:
      return "stray END_SYSEX";
    case DecodeErrorCode::kEmptySysex:
      return "empty sysex";
    case DecodeErrorCode::kSysexTooLong:
      return "sysex too long";
    case DecodeErrorCode::kMalformedMessage:
      return "malformed message";
    case DecodeErrorCode::kUnexpectedMessage:
      return "unexpected message";
  }
  return "decode error";
}

std::string command_name(std::uint8_t command) {
  if (command >= 0x80 && command < 0xF0) {
    switch (command & 0xF0) {
      case kDigitalMessage:
        return "DIGITAL_MESSAGE";
      case kReportAnalog:
        return "REPORT_ANALOG";
      case kReportDigital:
        return "REPORT_DIGITAL";
      case kAnalogMessage:
        return "ANALOG_MESSAGE";
      default:
        break;
    }
  }
  switch (command) {
    case kStartSysex:
      return "START_SYSEX";
    case kSetPinMode:
      return "SET_PIN_MODE";
    case kSetDigitalPinValue:
      return "SET_DIGITAL_PIN_VALUE";
    case kEndSysex:
      return "END_SYSEX";
    case kReportVersion:
      return "REPORT_VERSION";
    case kSystemReset:
      return "SYSTEM_RESET";
    default:
      return "command " + hex(command);
  }
}

std::string sysex_name(std::uint8_t sysex_id) {
  switch (sysex_id) {
    case kExtendedIdSysex:
      return "EXTENDED_ID";
    case kAnalogMappingQuery:
      return "ANALOG_MAPPING_QUERY";
    case kAnalogMappingResponse:
      return "ANALOG_MAPPING_RESPONSE";
    case kCapabilityQuery:
      return "CAPABILITY_QUERY";
    case kCapabilityResponse:
      return "CAPABILITY_RESPONSE";
    case kPinStateQuery:
      return "PIN_STATE_QUERY";
    case kPinStateResponse:
      return "PIN_STATE_RESPONSE";
    case kExtendedAnalog:
      return "EXTENDED_ANALOG";
    case kServoConfig:
      return "SERVO_CONFIG";
    case kStringData:
      return "STRING_DATA";
    case kReportFirmware:
      return "REPORT_FIRMWARE";
    case kSamplingInterval:
      return "SAMPLING_INTERVAL";
    default:
      return "sysex " + hex(sysex_id);
  }
}

std::string describe(const DecodeError& error) {
  switch (error.code) {
    case DecodeErrorCode::kStrayData:
      return bytes_text(error.length, "stray data") + " outside any message";
    case DecodeErrorCode::kUnknownCommand:
      return "unknown command " + hex(error.command) + " (" + bytes_text(error.length, "data") +
             " after it skipped)";
    case DecodeErrorCode::kTruncatedMessage:
      return subject(error) + " cut short after " + bytes_text(error.length, "data");
    case DecodeErrorCode::kUnterminatedSysex:
      return subject(error) + " cut short after " + bytes_text(error.length, "payload") +
             ", without END_SYSEX";
    case DecodeErrorCode::kStrayEndSysex:
      return "END_SYSEX (0xf7) without START_SYSEX";
    case DecodeErrorCode::kEmptySysex:
      return "empty sysex (START_SYSEX END_SYSEX without an id)";
    case DecodeErrorCode::kSysexTooLong:
      return subject(error) + " longer than " + bytes_text(error.length, "payload") +
             ", dropped up to its END_SYSEX";
    case DecodeErrorCode::kMalformedMessage:
      return "malformed " + subject(error) + ", " +
             bytes_text(error.length, error.command == kStartSysex ? "payload" : "data") + ": " +
             std::string(error.detail);
    case DecodeErrorCode::kUnexpectedMessage:
      return "unexpected " + subject(error) + ": a message the other end of the line sends";
  }
  return std::string(to_string(error.code));
}

}  // namespace relay::firmata
