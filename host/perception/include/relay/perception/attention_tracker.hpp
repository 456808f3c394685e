#pragma once

// Window of attention (grasping paper, section 3.2 and Fig. 3): once the target is recognized,
// later frames extract features only inside the axis-aligned box around its projected corners,
// grown by a margin; when the target is not found there, the full frame is searched again.
#include <opencv2/core.hpp>
#include <optional>

#include "relay/perception/target_recognizer.hpp"

namespace relay::perception {

struct AttentionConfig {
  // false: every frame is searched in full (the window is still reported, e.g. for the
  // background image); for comparisons.
  bool enabled = true;
  // The window is moved by the target's last displacement between frames (constant velocity),
  // so the margin only has to cover the change of motion, not the motion itself.
  bool predict_motion = true;
  // The window is grown by margin_fraction of its size plus margin_px on every side, so a target
  // that turns, speeds up or grows between frames is still inside. (Features at the border keep
  // their support regardless: the window search reads the pixels around it.)
  double margin_fraction = 0.08;
  int margin_px = 16;
  // Search the full frame right away in the same frame when the window search fails (the
  // paper's "initial process is repeated"); otherwise only from the next frame.
  bool full_search_on_loss = true;
};

enum class SearchMode { kFullFrame, kWindow, kRegion };

struct TrackResult {
  Recognition recognition;
  SearchMode mode = SearchMode::kFullFrame;  // where the recognizing (or last) search ran
  cv::Rect search_region;                    // pixels features were extracted from
  bool fell_back_to_full_frame = false;
  std::optional<cv::Rect> window;  // window of attention after this frame
};

class AttentionTracker {
 public:
  AttentionTracker(const TargetRecognizer& recognizer, AttentionConfig config = {});

  // One frame. Without a window, `region_mask` (e.g. the GMM foreground, full-frame size) limits
  // the initial search; empty means the whole frame.
  TrackResult update(const cv::Mat& frame, const cv::Mat& region_mask = {});

  const std::optional<cv::Rect>& window() const { return window_; }
  void reset() {
    window_.reset();
    motion_px_ = {};
  }

  // The window grown by the configured margin, clipped to the frame.
  cv::Rect search_window(const cv::Rect& window, cv::Size frame_size) const;
  // Where the next frame's search goes: the window moved by the last displacement (when
  // predict_motion is on) and grown by the margin, clipped to the frame; nullopt without a
  // window.
  std::optional<cv::Rect> next_search_window(cv::Size frame_size) const;

 private:
  const TargetRecognizer& recognizer_;
  AttentionConfig config_;
  std::optional<cv::Rect> window_;
  // Displacement of the window's center between the last two frames, when the target was found
  // in both (by any search); zero otherwise.
  cv::Point motion_px_;
};

// Background image of the grasping paper: the frame with the window of attention masked out
// (set to zero). Returns a copy; `valid` (optional) receives 255 where the background is known.
cv::Mat background_image(const cv::Mat& frame, const std::optional<cv::Rect>& window,
                         cv::Mat* valid = nullptr);

}  // namespace relay::perception
