#include "relay/conveyor/track_event.hpp"

namespace relay::conveyor {

std::string_view to_string(TrackEventKind kind) {
  switch (kind) {
    case TrackEventKind::kAppeared:
      return "appeared";
    case TrackEventKind::kConfirmed:
      return "confirmed";
    case TrackEventKind::kLost:
      return "lost";
    case TrackEventKind::kLeft:
      return "left";
  }
  return "unknown";
}

}  // namespace relay::conveyor
