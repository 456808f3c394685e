#pragma once

// Moving-target detection as in the mobile-robot paper (section 3): Gaussian smoothing, a
// Gaussian-mixture background model (Stauffer-Grimson, K = 3 as in the conveyor paper),
// morphological opening and closing, then connected components filtered by area.
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>
#include <vector>

namespace relay::perception {

struct MotionDetectorConfig {
  enum class Model {
    kMog,   // bgsegm MOG (KaewTraKulPong-Bowden Stauffer-Grimson), fixed 2.5 sigma match test
    kMog2,  // Zivkovic MOG2, adaptive number of mixtures, var_threshold applies
  };
  Model model = Model::kMog;
  int history = 200;
  int mixtures = 3;
  // Share of the mixture weight that counts as background (Stauffer-Grimson T). MOG only.
  double background_ratio = 0.7;
  double noise_sigma = 0.0;  // MOG: 0 lets OpenCV choose
  // Squared Mahalanobis distance to decide a match. MOG2 only (MOG's test is fixed at 2.5 sigma).
  double var_threshold = 16.0;
  // Negative: 1 / min(frames seen, history), the usual warm-up schedule.
  double learning_rate = -1.0;
  // Model intensity only: about half the time of BGR, but shapes whose gray level matches the
  // background are missed (measured recall on synthesized scenes drops from ~0.8 to ~0.5).
  bool grayscale = false;
  // The mixture model runs on the frame shrunk by this factor (INTER_AREA) and its mask is scaled
  // back (nearest) before morphology. 2 quarters the GMM's cost, the largest of the per-frame
  // chain; the mask then resolves 2 px, plenty for blobs of min_area_px. Must be 1 to 8.
  int model_downscale = 1;
  double blur_sigma = 1.0;
  int open_kernel_px = 3;
  int close_kernel_px = 7;
  int min_area_px = 120;
  int max_area_px = 640 * 480;
};

struct MotionBlob {
  cv::Rect box;
  cv::Point2d centroid;
  int area_px = 0;
};

struct MotionResult {
  cv::Mat foreground_mask;  // CV_8U, 255 = foreground after morphology
  std::vector<MotionBlob> blobs;
};

class MotionDetector {
 public:
  // Throws std::invalid_argument for inconsistent settings.
  explicit MotionDetector(MotionDetectorConfig config = {});

  // Frames must keep the size of the first one (std::invalid_argument otherwise).
  MotionResult apply(const cv::Mat& frame);

  std::uint64_t frames_seen() const { return frames_seen_; }
  const MotionDetectorConfig& config() const { return config_; }
  void reset();

 private:
  MotionDetectorConfig config_;
  cv::Ptr<cv::BackgroundSubtractor> model_;
  cv::Mat open_kernel_;
  cv::Mat close_kernel_;
  cv::Mat gray_;   // per-frame buffers, reused
  cv::Mat small_;  // frame at model resolution
  cv::Mat blurred_;
  cv::Mat model_mask_;  // mask at model resolution, reused
  cv::Size frame_size_;
  std::uint64_t frames_seen_ = 0;
};

// Pixel-wise agreement of a predicted foreground mask with a ground-truth mask (both CV_8U,
// nonzero = foreground, equal size; std::invalid_argument otherwise).
struct MaskScore {
  std::int64_t true_positive = 0;
  std::int64_t false_positive = 0;
  std::int64_t false_negative = 0;
  double precision = 0.0;  // 1 when nothing was predicted
  double recall = 0.0;     // 1 when there was nothing to find
  double f1 = 0.0;
};
MaskScore score_mask(const cv::Mat& predicted, const cv::Mat& truth);

// Connected components of a binary mask with area in [min_area_px, max_area_px].
std::vector<MotionBlob> find_blobs(const cv::Mat& mask, int min_area_px, int max_area_px);

}  // namespace relay::perception
