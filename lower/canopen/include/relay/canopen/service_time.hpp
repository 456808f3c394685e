#pragma once

#include <chrono>
#include <functional>
#include <optional>

#include "relay/can/can_frame.hpp"

namespace relay::canopen {

// The master's services (SdoClient, HeartbeatConsumer, Cia402StateMachine) own no timer and read
// no clock: every call that can start or end a wait takes `now`, and deadline() says when they
// next want tick(now). Production wakes them with one asio timer (Cia402Drive); tests pass a
// fake time and never sleep, as the drive simulator does with SimTime.
using SteadyTime = std::chrono::steady_clock::time_point;

// Where a service puts the frames it sends.
using SendFrame = std::function<void(const can::CanFrame&)>;

inline std::optional<SteadyTime> earliest(std::optional<SteadyTime> a,
                                          std::optional<SteadyTime> b) {
  if (!a) return b;
  if (!b) return a;
  return *a < *b ? a : b;
}

}  // namespace relay::canopen
