#pragma once

#include <chrono>
#include <optional>

#include "relay/canopen/nmt.hpp"
#include "relay/canopen/service_time.hpp"

namespace relay::canopen {

// What one received heartbeat tells: the node's NMT state now and before.
struct HeartbeatEvent {
  std::optional<NmtState> previous;  // nullopt for the first heartbeat ever seen
  NmtState state = NmtState::kBootUp;
  bool changed() const { return previous != state; }
};

// Supervises one node's heartbeat (CiA 301 heartbeat consumer): records the NMT state of every
// heartbeat and, while supervising, reports the node lost when none came for `timeout`. No
// timer, no clock: see service_time.hpp.
class HeartbeatConsumer {
 public:
  explicit HeartbeatConsumer(std::chrono::milliseconds timeout) : timeout_(timeout) {}

  // Every heartbeat (boot-up included) of the node; restarts the timeout while supervising.
  HeartbeatEvent handle_heartbeat(NmtState state, SteadyTime now);
  // Supervision from now on: lost unless a heartbeat comes within the timeout.
  void start(SteadyTime now);
  // No more supervision (the state is still recorded).
  void stop() { deadline_.reset(); }
  bool supervising() const { return deadline_.has_value(); }

  // True once, when the timeout has run out: the node is lost and supervision stops (start()
  // again after a new bring-up).
  bool tick(SteadyTime now);
  std::optional<SteadyTime> deadline() const { return deadline_; }

  const std::optional<NmtState>& state() const { return state_; }
  std::chrono::milliseconds timeout() const { return timeout_; }

 private:
  std::chrono::milliseconds timeout_;
  std::optional<NmtState> state_;
  std::optional<SteadyTime> deadline_;
};

}  // namespace relay::canopen
