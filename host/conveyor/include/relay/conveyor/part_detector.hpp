#pragma once

// Parts on the belt from overhead camera frames (conveyor paper, "Initialize the GMM" and
// "Activation of the robot base"): the Gaussian-mixture background model of
// relay::perception::MotionDetector (Stauffer-Grimson, K = 3) gives the foreground, and each blob
// becomes a Part with its region properties, sized against the part expected at this resolution.
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "relay/cell/paper_cell.hpp"
#include "relay/conveyor/input_error.hpp"
#include "relay/conveyor/part.hpp"
#include "relay/perception/motion_detector.hpp"

namespace relay::conveyor {

// The background model's settings for the cell. Differences from the mobile robot's defaults:
// - noise_sigma 4: MOG calls a pixel belt when |x - mean|^2 < 2.5^2 * (sum of the three channel
//   variances), each variance at least noise_sigma^2, so a colour is foreground from about
//   4.3 noise_sigma (17 BGR levels here) from the belt's mean, or more where the belt's texture
//   taught the model a wider variance. MOG's automatic noise_sigma (15) would need 65 levels,
//   and the paper's point is finding parts close to the belt's colour.
// - background_ratio 0.6: at the paper's belt speed (17 mm/s, under 1 px a frame) a pixel stays
//   under a part for over a second; with 0.7 the belt's component of a textured belt falls below
//   the ratio while it does, the part's own component becomes background and the trailing half of
//   a part close to the belt's colour disappears (centroid 3 px ahead on the synthetic belt).
// - blur_sigma 0.5 and close_kernel_px 3: the blur and a part's anti-aliased edge make a
//   high-contrast part's blob about 1.5 px wider on every side, and a 5 px closing then bridges
//   the rest of a 6 px (4.4 mm) gap; with these two such parts stay two blobs on the synthetic
//   belt (a 4 px gap still merges). The detector fills holes in each blob, which is what a
//   larger closing did for low-contrast parts.
perception::MotionDetectorConfig default_belt_motion_config();

struct PartDetectorConfig {
  // Pixel sizes in here (blur, kernels) are at reference_width_px and scale with the frame's
  // width when scale_motion_with_frame is set; the area limits are replaced by the detector's.
  perception::MotionDetectorConfig motion = default_belt_motion_config();
  bool scale_motion_with_frame = true;
  // The part (20 x 20 mm in the paper) and the camera scale: 1.36 px/mm at 640 x 480 from 700 mm.
  // Other widths scale it by width / reference_width_px, i.e. the same horizontal field of view
  // and square pixels; a camera whose 720p mode crops instead needs its own px_per_mm.
  double part_side_mm = 20.0;
  double px_per_mm = cell::paper::kPxPerMm640;
  int reference_width_px = static_cast<int>(cell::paper::kCalibrationWidthPx);
  // Area limits relative to the expected part (side^2). Below min: noise, not reported. Above
  // max: flagged kMerged. Partial parts at the border only need min_partial_area_ratio.
  double min_area_ratio = 0.5;
  double max_area_ratio = 1.5;
  double min_partial_area_ratio = 0.15;
  // Above this (and not partial): flagged kIrregular. A square is 1, two squares side by side 2.
  double max_elongation = 1.5;
  // A blob whose box comes within this many pixels of the border is partial.
  int border_margin_px = 1;
};

struct PartDetection {
  std::vector<Part> parts;  // kept blobs, by increasing u
  int rejected_small = 0;   // blobs from 2 % of a part up to the area limits, not kept
  cv::Mat foreground_mask;  // CV_8UC1, 255 = foreground, as the background model left it
  // Steady-clock times: the MotionDetector call (blur, mixture model, morphology, labelling) and
  // the region properties.
  double gmm_ms = 0.0;
  double regions_ms = 0.0;
};

class PartDetector {
 public:
  // Throws std::invalid_argument for inconsistent settings (also the MotionDetector's own).
  explicit PartDetector(PartDetectorConfig config = {});
  ~PartDetector();
  PartDetector(PartDetector&&) noexcept;
  PartDetector& operator=(PartDetector&&) noexcept;

  // A BGR frame (CV_8UC3) of the run's size; the first frame fixes the size and the scale.
  InputResult<PartDetection> detect(const cv::Mat& frame);

  // Forgets the background model and the frame size: the next frame starts a new run.
  void reset();

  // Of the current run (0 before the first frame).
  double part_side_px() const { return part_side_px_; }
  double frame_scale() const { return frame_scale_; }
  cv::Size frame_size() const { return frame_size_; }
  std::uint64_t frames_seen() const;
  const PartDetectorConfig& config() const { return config_; }

  // The expected part side in pixels for a frame `width_px` wide.
  double part_side_px_for_width(int width_px) const;

 private:
  InputResult<bool> start_run(cv::Size size);
  bool measure(const cv::Mat& foreground, const perception::MotionBlob& blob, Part& part) const;

  PartDetectorConfig config_;
  std::unique_ptr<perception::MotionDetector> motion_;
  cv::Size frame_size_;
  double frame_scale_ = 0.0;
  double part_side_px_ = 0.0;
};

}  // namespace relay::conveyor
