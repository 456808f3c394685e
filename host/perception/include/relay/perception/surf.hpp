#pragma once

// SURF (Bay, Ess, Tuytelaars, Van Gool, "Speeded-Up Robust Features", CVIU 2008), written for this
// project because Debian's OpenCV ships without the nonfree xfeatures2d module.
//
// Drop-in cv::Feature2D: detect / compute / detectAndCompute behave like OpenCV's own detectors.
//
// Keypoint conventions (same as OpenCV's SURF so thresholds and sizes are comparable):
//   * KeyPoint::size     interpolated box-filter side in pixels; the scale is s = 1.2 * size / 9.
//   * KeyPoint::angle    dominant orientation in degrees [0, 360) in image axes (y down);
//                        0 in upright (U-SURF) mode.
//   * KeyPoint::response det(H) of the normalized box-filter Hessian.
//   * KeyPoint::octave   octave index (0 = finest).
//   * KeyPoint::class_id sign of the Laplacian (trace of H): 1 if trace > 0 (dark blob on a bright
//                        background), 0 otherwise. Matching only needs to compare features of equal
//                        class_id.
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

namespace relay::perception {

struct SurfParams {
  // Threshold on det(H) = Dxx Dyy - (0.9 Dxy)^2 of 0..255 intensities, each lobe of a box filter
  // normalized by its own area: the scale of OpenCV's xfeatures2d SURF hessianThreshold (the
  // reference), so thresholds carry over. 400 is the value OpenCV's tutorials use; here it gives
  // about 2000 keypoints on graf1 resized to 640x480, as the reference does. (Normalizing by the
  // whole filter area, side^2, as Bay et al. write it, makes det(H) 20 to 29 times smaller.)
  double hessian_threshold = 400.0;
  int octaves = 4;
  // Filter sizes per octave; extrema are searched in the inner intervals - 2 layers. Must be >= 3.
  int intervals = 4;
  // Sampling step of the first octave in pixels; doubled per octave.
  int initial_sampling_step = 1;
  // U-SURF: skip orientation assignment, descriptors in image axes.
  bool upright = false;
};

class Surf : public cv::Feature2D {
 public:
  explicit Surf(const SurfParams& params = {});
  ~Surf() override;

  static cv::Ptr<Surf> create(const SurfParams& params = {});
  static cv::Ptr<Surf> create(double hessian_threshold, int octaves = 4, int intervals = 4,
                              bool upright = false, int initial_sampling_step = 1);

  // Accepts 8-bit 1/3/4-channel and 16-bit 1/3/4-channel images (converted to 8-bit gray);
  // other depths throw cv::Exception(StsUnsupportedFormat). An empty image yields no keypoints.
  // With useProvidedKeypoints the given keypoints keep their position and size; orientation is
  // recomputed, class_id is kept when it is already 0/1 (a Laplacian sign from this detector) and
  // computed from the trace at the keypoint's size otherwise; keypoints outside the image are
  // dropped.
  void detectAndCompute(cv::InputArray image, cv::InputArray mask,
                        std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                        bool useProvidedKeypoints = false) override;

  // Keypoints of `image` whose position lies in `roi` (clipped to the image), in full-image
  // coordinates. Only the ROI's responses are computed, but filters and descriptors read the
  // pixels around it, so the result equals the full-frame keypoints inside the ROI (descriptors of
  // coarse keypoints whose window leaves the read region excepted) without a cropped image's
  // border effects. The window of attention uses it.
  void detect_and_compute_in(cv::InputArray image, const cv::Rect& roi,
                             std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
                             int max_keypoints = 0);

  int descriptorSize() const override { return 64; }
  int descriptorType() const override { return CV_32F; }
  int defaultNorm() const override { return cv::NORM_L2; }
  cv::String getDefaultName() const override { return "relay.perception.Surf"; }
  bool empty() const override { return false; }

  // Which box-filter kernels compute the responses on this machine (chosen at run time).
  static const char* response_kernels();

  const SurfParams& params() const { return params_; }
  void set_params(const SurfParams& params);

 private:
  struct Workspace;

  void run(cv::InputArray image, cv::Rect roi, cv::InputArray mask,
           std::vector<cv::KeyPoint>& keypoints, cv::OutputArray descriptors,
           bool useProvidedKeypoints, int max_keypoints = 0);

  SurfParams params_;
  // Integral image, response layers and work lists reused across calls (see surf.cpp); the mutex
  // keeps concurrent calls on one object from sharing them.
  std::unique_ptr<Workspace> workspace_;
  std::mutex workspace_mutex_;
};

}  // namespace relay::perception
