#include "relay/decision/avoidance_policy.hpp"

#include "relay/decision/corridor_policy.hpp"
#include "relay/decision/obstacle_avoidance.hpp"

namespace relay::decision {

std::unique_ptr<AvoidancePolicy> make_avoidance_policy(PolicyKind kind,
                                                       const PlatformConfig& platform) {
  switch (kind) {
    case PolicyKind::kPaper:
      return std::make_unique<ObstacleAvoidance>(platform);
    case PolicyKind::kCorridor:
      return std::make_unique<CorridorPolicy>(platform);
  }
  return std::make_unique<ObstacleAvoidance>(platform);
}

}  // namespace relay::decision
