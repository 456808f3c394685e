#pragma once

// Why a frame or a tracker update was refused. Per-frame input is an expected event on a real
// camera link (a dropped frame arrives empty, a driver switches mode), so the per-frame calls
// return Expected<T, InputError> instead of throwing; the caller decides whether to skip the frame
// or to stop. Configuration errors, found once at construction, throw std::invalid_argument.
#include <string>
#include <string_view>

#include "relay/expected.hpp"

namespace relay::conveyor {

enum class InputErrorCode {
  kEmptyFrame,
  kWrongFrameType,     // not CV_8UC3 (BGR)
  kFrameTooSmall,      // a part would be too few pixels across to measure
  kFrameSizeChanged,   // a run keeps the size of its first frame; reset() starts a new run
  kTimeNotFinite,      // NaN or infinite time stamp
  kTimeNotIncreasing,  // time stamps must increase strictly within a run
};

std::string_view to_string(InputErrorCode code);

struct InputError {
  InputErrorCode code = InputErrorCode::kEmptyFrame;
  // One line with the values involved, e.g. "frame size changed from 640x480 to 320x240".
  std::string message;
};

template <typename T>
using InputResult = Expected<T, InputError>;

}  // namespace relay::conveyor
