#pragma once

#include <memory>
#include <optional>
#include <string>

#include "relay/decision/decision.hpp"
#include "relay/fusion/target_approach_policy.hpp"
#include "relay/host/host_config.hpp"
#include "relay/outbox/outbox.hpp"
#include "relay/perception/perception_runner.hpp"
#include "relay/perception/scene_synthesizer.hpp"

namespace relay::host {

struct CameraCounters {
  std::uint64_t frames = 0;
  std::uint64_t recognized = 0;
  double fps = 0.0;
  std::int64_t target_decisions = 0;  // commands decided by the target rather than the laser
};

// The camera side of the host: a frame source (a device, a file, an image sequence, or the scene
// synthesizer), the perception runner on its own thread, its detections into the outbox, and
// the target approach policy that fuses the latest observation with the obstacle decision.
class CameraPipeline {
 public:
  // Throws cli::UsageError for a template or source that cannot be opened.
  CameraPipeline(const CameraConfig& config, std::int32_t robot_id, std::int64_t last_frame_seq,
                 outbox::Outbox& outbox);
  ~CameraPipeline();

  void start();
  void stop();

  // The command to issue for this obstacle decision, and the text that explains it.
  fusion::ApproachDecision fuse(const decision::Decision& obstacle) const;

  CameraCounters counters() const;

 private:
  class OutboxSink;

  std::unique_ptr<perception::SceneSynthesizer> synthesizer_;  // for source "synth"
  std::unique_ptr<OutboxSink> sink_;
  std::unique_ptr<perception::PerceptionRunner> runner_;
  fusion::TargetApproachPolicy policy_;
  mutable std::int64_t target_decisions_ = 0;
};

}  // namespace relay::host
