#include "relay/canopen/heartbeat_consumer.hpp"

namespace relay::canopen {

HeartbeatEvent HeartbeatConsumer::handle_heartbeat(NmtState state, SteadyTime now) {
  HeartbeatEvent event{state_, state};
  state_ = state;
  if (deadline_) deadline_ = now + timeout_;
  return event;
}

void HeartbeatConsumer::start(SteadyTime now) {
  deadline_ = now + timeout_;
}

bool HeartbeatConsumer::tick(SteadyTime now) {
  if (!deadline_ || now < *deadline_) return false;
  deadline_.reset();
  return true;
}

}  // namespace relay::canopen
