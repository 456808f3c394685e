#pragma once

// Ground-truth frames of the conveyor cell for the tests: a textured belt (moving with the parts,
// or still) across a textured, static surround, parts drawn as filled squares at known centres
// and angles, sensor noise and a slow brightness change. Every frame is a pure function of the
// configuration and the frame index.
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <vector>

namespace relay::conveyor::test {

// The paper's camera: 1.36 px/mm at 640 px wide, same field of view at other widths.
double part_side_px_for_width(int width_px);

struct ScenePart {
  double u_px_at_zero = 0.0;  // centre's u at t = 0 (the part moves with the belt)
  double v_px = 0.0;
  double angle_deg = 0.0;  // positive turns +u towards +v
  cv::Scalar bgr{200, 60, 40};
  double visible_from_s = 0.0;  // placed on the belt at this time
  double visible_until_s = std::numeric_limits<double>::infinity();
  std::vector<int> hidden_frames;  // frames in which it is not drawn (a missed sighting)
  double side_px = 0.0;            // 0: the scene's part side
};

struct BeltSceneConfig {
  cv::Size frame_size{640, 480};
  double fps = 30.0;
  double part_side_px = 0.0;  // 0: part_side_px_for_width(frame_size.width)
  double belt_speed_px_s = 180.0;
  bool belt_texture_moves = true;
  double duration_s = 20.0;  // the moving belt's texture is long enough for this
  // Belt rows as fractions of the height; the surround is above and below.
  double belt_top = 0.15;
  double belt_bottom = 0.85;
  cv::Scalar belt_bgr{70, 74, 72};
  double belt_texture_amplitude = 6.0;  // gray levels, peak
  cv::Scalar surround_bgr{150, 160, 165};
  double surround_texture_amplitude = 30.0;
  double noise_sigma = 2.5;
  double brightness_gain_per_s = 0.01;  // gain = 1 + this * t
  std::uint64_t seed = 7;
  std::vector<ScenePart> parts;
};

struct TruthPart {
  std::size_t index = 0;  // into BeltSceneConfig::parts
  double u_px = 0.0;
  double v_px = 0.0;
  double angle_deg = 0.0;
  bool whole = false;  // every corner inside the frame
};

struct SceneFrame {
  cv::Mat image;  // CV_8UC3
  double time_s = 0.0;
  std::vector<TruthPart> parts;  // drawn in this frame (at least partly inside)
};

class BeltScene {
 public:
  explicit BeltScene(BeltSceneConfig config);

  SceneFrame render(int frame_index) const;
  double time_of(int frame_index) const { return frame_index / config_.fps; }
  double part_side_px() const { return side_px_; }
  const BeltSceneConfig& config() const { return config_; }

 private:
  BeltSceneConfig config_;
  double side_px_;
  cv::Rect belt_rows_;
  cv::Mat surround_;      // CV_8UC3, frame size
  cv::Mat belt_texture_;  // CV_8UC3, belt height x (width + travel)
  // Sensor noise, CV_16SC3: a few frames drawn once and used in turn, since drawing a frame of
  // normal deviates costs more than the detector does.
  std::vector<cv::Mat> noise_;
};

}  // namespace relay::conveyor::test
