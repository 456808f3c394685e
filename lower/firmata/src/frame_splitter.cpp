#include "relay/firmata/frame_splitter.hpp"

#include <utility>

namespace relay::firmata {
namespace {

FrameSplitter::Item failure(DecodeErrorCode code, std::uint8_t command, std::size_t length,
                            std::uint8_t sysex_id = kNoSysexId) {
  return Unexpected(DecodeError{code, command, sysex_id, length, {}});
}

}  // namespace

std::optional<std::size_t> fixed_data_length(std::uint8_t command, Direction direction) {
  if (command < 0x80) return std::nullopt;
  if (command < 0xF0) {
    switch (command & 0xF0) {
      case kDigitalMessage:
      case kAnalogMessage:
        return 2;
      case kReportAnalog:
      case kReportDigital:
        return 1;
      default:
        return std::nullopt;  // 0x80, 0xA0, 0xB0: MIDI messages Firmata does not use
    }
  }
  switch (command) {
    case kSetPinMode:
    case kSetDigitalPinValue:
      return 2;
    case kReportVersion:
      return direction == Direction::kToHost ? 2 : 0;
    case kSystemReset:
      return 0;
    default:
      return std::nullopt;
  }
}

FrameSplitter::FrameSplitter(Direction direction, std::size_t max_sysex_bytes)
    : direction_(direction), max_sysex_bytes_(max_sysex_bytes) {}

void FrameSplitter::reset() {
  state_ = State::kIdle;
  run_length_ = 0;
  Bytes().swap(buffer_);
}

void FrameSplitter::feed(std::span<const std::uint8_t> bytes, std::vector<Item>& out) {
  for (const std::uint8_t byte : bytes) {
    if ((byte & 0x80) != 0) {
      command_byte(byte, out);
    } else {
      data_byte(byte, out);
    }
  }
}

void FrameSplitter::end_skip_run(std::vector<Item>& out) {
  if (command_ == 0) {
    out.push_back(failure(DecodeErrorCode::kStrayData, 0, run_length_));
  } else {
    out.push_back(failure(DecodeErrorCode::kUnknownCommand, command_, run_length_));
  }
  run_length_ = 0;
  state_ = State::kIdle;
}

// Ends what a command byte interrupts; END_SYSEX completing a sysex is handled by the caller.
void FrameSplitter::end_current(std::vector<Item>& out) {
  switch (state_) {
    case State::kIdle:
      break;
    case State::kFixed:
      out.push_back(failure(DecodeErrorCode::kTruncatedMessage, command_, buffer_.size()));
      buffer_.clear();
      break;
    case State::kSysex: {
      const std::uint8_t id = buffer_.empty() ? kNoSysexId : buffer_.front();
      const std::size_t payload = buffer_.empty() ? 0 : buffer_.size() - 1;
      out.push_back(failure(DecodeErrorCode::kUnterminatedSysex, kStartSysex, payload, id));
      buffer_.clear();
      break;
    }
    case State::kSysexOverflow:
      break;  // reported when the limit was passed
    case State::kSkipping:
      end_skip_run(out);
      break;
  }
  state_ = State::kIdle;
}

void FrameSplitter::command_byte(std::uint8_t byte, std::vector<Item>& out) {
  if (byte == kEndSysex && state_ == State::kSysex) {
    if (buffer_.empty()) {
      out.push_back(failure(DecodeErrorCode::kEmptySysex, kStartSysex, 0));
    } else {
      out.push_back(Frame{kStartSysex, std::move(buffer_)});
      buffer_.clear();
    }
    state_ = State::kIdle;
    return;
  }
  if (byte == kEndSysex && state_ == State::kSysexOverflow) {
    state_ = State::kIdle;
    return;
  }
  end_current(out);

  if (byte == kStartSysex) {
    state_ = State::kSysex;
    buffer_.clear();
    return;
  }
  if (byte == kEndSysex) {
    out.push_back(failure(DecodeErrorCode::kStrayEndSysex, kEndSysex, 0));
    return;
  }
  const std::optional<std::size_t> length = fixed_data_length(byte, direction_);
  if (!length) {
    state_ = State::kSkipping;
    command_ = byte;
    run_length_ = 0;
    return;
  }
  if (*length == 0) {
    out.push_back(Frame{byte, {}});
    return;
  }
  state_ = State::kFixed;
  command_ = byte;
  expected_ = *length;
  buffer_.clear();
}

void FrameSplitter::data_byte(std::uint8_t byte, std::vector<Item>& out) {
  switch (state_) {
    case State::kIdle:
      state_ = State::kSkipping;
      command_ = 0;
      run_length_ = 0;
      [[fallthrough]];
    case State::kSkipping:
      if (++run_length_ >= kMaxReportedRun) end_skip_run(out);
      return;
    case State::kFixed:
      buffer_.push_back(byte);
      if (buffer_.size() == expected_) {
        out.push_back(Frame{command_, std::move(buffer_)});
        buffer_.clear();
        state_ = State::kIdle;
      }
      return;
    case State::kSysex:
      // The id is not payload: the limit is on what follows it.
      if (buffer_.size() > max_sysex_bytes_) {
        out.push_back(failure(DecodeErrorCode::kSysexTooLong, kStartSysex, max_sysex_bytes_,
                              buffer_.front()));
        Bytes().swap(buffer_);
        state_ = State::kSysexOverflow;
        return;
      }
      buffer_.push_back(byte);
      return;
    case State::kSysexOverflow:
      return;
  }
}

}  // namespace relay::firmata
