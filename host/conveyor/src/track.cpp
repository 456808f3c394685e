#include "relay/conveyor/track.hpp"

namespace relay::conveyor {

std::string_view to_string(TrackStatus status) {
  switch (status) {
    case TrackStatus::kTentative:
      return "tentative";
    case TrackStatus::kConfirmed:
      return "confirmed";
  }
  return "unknown";
}

}  // namespace relay::conveyor
