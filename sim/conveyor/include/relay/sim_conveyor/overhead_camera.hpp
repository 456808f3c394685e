#pragma once

#include <memory>
#include <opencv2/core/mat.hpp>

#include "relay/sim_conveyor/belt_world.hpp"
#include "relay/sim_conveyor/conveyor_scenario.hpp"
#include "relay/sim_conveyor/frame_truth.hpp"
#include "relay/sim_conveyor/lighting.hpp"

namespace relay::sim_conveyor {

struct RenderedFrame {
  cv::Mat image;  // CV_8UC3, BGR, the scenario's camera resolution
  FrameTruth truth;
};

// The web camera above the belt: orthographic onto the belt plane at px_per_mm(width), with
// pixel (col, row) standing for the point (u, v) = (col, row). A frame is the static surround,
// the belt's texture moved by the belt's travel, the parts as anti-aliased squares (lifted ones
// over the rest), all lit by Lighting (gain, offset, vignetting), plus Gaussian sensor noise.
// The noise of a frame is drawn from the seed and the frame's time, so two renders at the same
// time differ only where their worlds do. Not thread-safe: a render reuses the camera's buffers.
class OverheadCamera {
 public:
  // The resolution is scenario.camera's; the world to render should come from the same scenario
  // (the camera draws the belt band and surround its own scenario describes). Throws
  // ScenarioError for a scenario that fails validate().
  explicit OverheadCamera(const ConveyorScenario& scenario);
  ~OverheadCamera();
  OverheadCamera(OverheadCamera&&) noexcept;
  OverheadCamera& operator=(OverheadCamera&&) noexcept;

  // The world as it is now, under the light of time_s (normally world.time_s()).
  RenderedFrame render(const BeltWorld& world, double time_s);
  // The same into `bgr`, whose buffer is reused when it already has the frame's size and type.
  FrameTruth render_into(const BeltWorld& world, double time_s, cv::Mat& bgr);
  // The truth alone, without drawing.
  FrameTruth truth(const BeltWorld& world, double time_s) const;

  int width_px() const;
  int height_px() const;
  double px_per_mm() const;
  const Lighting& lighting() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace relay::sim_conveyor
