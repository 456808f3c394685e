#include "relay/host/camera_pipeline.hpp"

#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "relay/cli/cli.hpp"
#include "relay/perception/frame_source.hpp"

namespace relay::host {

// Detections leave the perception thread through the outbox, which never blocks.
class CameraPipeline::OutboxSink final : public perception::DetectionSink {
 public:
  OutboxSink(outbox::Outbox& outbox, std::int32_t robot_id, std::int64_t frame_base)
      : outbox_(outbox), robot_id_(robot_id), frame_base_(frame_base) {}

  bool offer(const perception::Detection& d) noexcept override {
    try {
      outbox::DetectionRecord r;
      r.robot_id = robot_id_;
      // Frame numbers continue from what the database holds, like every other sequence.
      r.frame_seq = frame_base_ + 1 + static_cast<std::int64_t>(d.frame_seq);
      r.kind = std::string(perception::to_string(d.kind));
      if (r.frame_seq != last_frame_) {
        last_frame_ = r.frame_seq;
        next_idx_.fill(0);
      }
      r.idx = next_idx_[static_cast<std::size_t>(d.kind) % next_idx_.size()]++;
      r.time = std::chrono::time_point_cast<std::chrono::microseconds>(d.time);
      r.box = {{d.x_px, d.y_px, d.w_px, d.h_px}};
      for (const auto& c : d.corners) {
        r.corners.push_back(c.x_px);
        r.corners.push_back(c.y_px);
      }
      r.score = d.score;
      r.inliers = d.inliers;
      return outbox_.push(std::move(r));
    } catch (const std::bad_alloc&) {
      return false;
    }
  }

 private:
  outbox::Outbox& outbox_;
  std::int32_t robot_id_;
  std::int64_t frame_base_;
  std::int64_t last_frame_ = -1;
  std::array<std::int32_t, 8> next_idx_{};
};

CameraPipeline::CameraPipeline(const CameraConfig& config, std::int32_t robot_id,
                               std::int64_t last_frame_seq, outbox::Outbox& outbox) {
  const cv::Mat templ = cv::imread(config.template_image, cv::IMREAD_COLOR);
  if (templ.empty()) {
    throw cli::UsageError("config key \"camera.template\": cannot read image \"" +
                          config.template_image + "\"");
  }
  std::unique_ptr<perception::FrameSource> source;
  if (config.source == "synth") {
    synthesizer_ = std::make_unique<perception::SceneSynthesizer>(templ, perception::SceneConfig{});
    source = std::make_unique<perception::SyntheticFrameSource>(
        *synthesizer_, std::numeric_limits<int>::max(), config.max_fps);
  } else {
    try {
      source = perception::open_frame_source(config.source);
    } catch (const std::exception& e) {
      throw cli::UsageError("config key \"camera.source\": " + std::string(e.what()));
    }
  }
  sink_ = std::make_unique<OutboxSink>(outbox, robot_id, last_frame_seq);
  perception::RunnerConfig runner;
  runner.max_rate_hz = config.max_fps;
  runner.geometry.template_width_mm = config.template_width_mm;
  runner_ =
      std::make_unique<perception::PerceptionRunner>(std::move(source), templ, runner, sink_.get());
}

CameraPipeline::~CameraPipeline() {
  stop();
}

void CameraPipeline::start() {
  runner_->start();
}
void CameraPipeline::stop() {
  if (runner_) runner_->stop();
}

fusion::ApproachDecision CameraPipeline::fuse(const decision::Decision& obstacle) const {
  std::optional<perception::TargetObservation> target;
  if (auto latest = runner_->latest()) target = latest->observation;
  fusion::ApproachDecision d = policy_.decide(obstacle, target, std::chrono::system_clock::now());
  if (d.target_used) ++target_decisions_;
  return d;
}

CameraCounters CameraPipeline::counters() const {
  const perception::RunnerStats s = runner_->stats();
  return {s.frames_processed, s.frames_recognized, s.fps, target_decisions_};
}

}  // namespace relay::host
