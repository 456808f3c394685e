#include "relay/perception/scene_synthesizer.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::perception {
namespace {

constexpr double kTwoPi = 2.0 * CV_PI;

cv::Mat to_bgr(const cv::Mat& image) {
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    bgr = image.clone();
  }
  if (bgr.depth() != CV_8U) bgr.convertTo(bgr, CV_8U);
  return bgr;
}

// Reflects a coordinate moving freely on a line back into [0, span] (a triangle wave), so the
// position at any frame is known in closed form.
float bounce(float position, float span) {
  if (span <= 0.f) return 0.f;
  const float period = 2.f * span;
  float p = std::fmod(position, period);
  if (p < 0.f) p += period;
  return p <= span ? p : period - p;
}

cv::Mat make_background(cv::Size size, cv::RNG& rng) {
  cv::Mat bg(size, CV_8UC3, cv::Scalar(110, 115, 120));
  // Large soft shapes and a few sharp ones: enough texture for features, like a real room.
  for (int i = 0; i < 60; ++i) {
    const cv::Point c(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const cv::Scalar color(rng.uniform(40, 220), rng.uniform(40, 220), rng.uniform(40, 220));
    if (i % 3 == 0) {
      cv::circle(bg, c, rng.uniform(8, 60), color, cv::FILLED, cv::LINE_AA);
    } else {
      const cv::Point d(rng.uniform(10, 120), rng.uniform(10, 90));
      cv::rectangle(bg, c, c + d, color, cv::FILLED, cv::LINE_AA);
    }
  }
  cv::GaussianBlur(bg, bg, cv::Size(0, 0), 1.2);
  cv::Mat grain(size, CV_16SC3);
  rng.fill(grain, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(6));
  cv::Mat bg_s;
  bg.convertTo(bg_s, CV_16SC3);
  bg_s += grain;
  bg_s.convertTo(bg, CV_8UC3);
  return bg;
}

}  // namespace

SceneSynthesizer::SceneSynthesizer(const cv::Mat& template_image, SceneConfig config)
    : config_(std::move(config)) {
  if (template_image.empty()) throw std::invalid_argument("SceneSynthesizer: empty template");
  if (config_.frame_size.width < 64 || config_.frame_size.height < 64) {
    throw std::invalid_argument("SceneSynthesizer: frame size below 64 x 64");
  }
  template_ = to_bgr(template_image);
  cv::RNG rng(config_.seed * 0x9E3779B97F4A7C15ULL + 17);
  for (const cv::Rect2f& r : config_.occluders) {
    const cv::Rect box = cv::Rect(r) & cv::Rect(0, 0, template_.cols, template_.rows);
    if (box.empty()) continue;
    // Coarse random blocks: distinct from the template, so features there stop matching.
    cv::Mat clutter(std::max(1, box.height / 6), std::max(1, box.width / 6), CV_8UC3);
    rng.fill(clutter, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::resize(clutter, template_(box), box.size(), 0, 0, cv::INTER_NEAREST);
  }
  background_ = make_background(config_.frame_size, rng);
  const float w = static_cast<float>(config_.frame_size.width);
  const float h = static_cast<float>(config_.frame_size.height);
  for (int i = 0; i < config_.distractor_count; ++i) {
    Distractor d;
    d.shape = i % 3;
    d.size = cv::Size2f(rng.uniform(30.f, 80.f), rng.uniform(30.f, 80.f));
    d.start = cv::Point2f(rng.uniform(0.f, w), rng.uniform(0.f, h));
    const float speed = rng.uniform(2.f, 6.f);
    const float heading = rng.uniform(0.f, static_cast<float>(kTwoPi));
    d.velocity = cv::Point2f(speed * std::cos(heading), speed * std::sin(heading));
    d.color = cv::Scalar(rng.uniform(0, 255), rng.uniform(0, 255), rng.uniform(0, 255));
    distractors_.push_back(d);
  }
}

cv::Matx33d SceneSynthesizer::homography(int frame_index) const {
  const SceneConfig& c = config_;
  const double phase = kTwoPi * frame_index / std::max(1, c.target_period_frames);
  const double tx = c.frame_size.width / 2.0 + c.target_motion_px * std::cos(phase);
  const double ty = c.frame_size.height / 2.0 + 0.6 * c.target_motion_px * std::sin(phase);
  const double theta = c.target_rotation_deg * CV_PI / 180.0 * std::sin(phase);
  const double scale = c.target_scale * (1.0 + c.target_scale_swing * std::sin(0.5 * phase));
  const double px = c.target_perspective * std::sin(phase);
  const double py = c.target_perspective * std::cos(phase) * 0.5;
  const cv::Matx33d to_center(1, 0, -template_.cols / 2.0, 0, 1, -template_.rows / 2.0, 0, 0, 1);
  const cv::Matx33d perspective(1, 0, 0, 0, 1, 0, px, py, 1);
  const cv::Matx33d rotate_scale(scale * std::cos(theta), -scale * std::sin(theta), 0,
                                 scale * std::sin(theta), scale * std::cos(theta), 0, 0, 0, 1);
  const cv::Matx33d place(1, 0, tx, 0, 1, ty, 0, 0, 1);
  cv::Matx33d H = place * rotate_scale * perspective * to_center;
  return H * (1.0 / H(2, 2));
}

SyntheticFrame SceneSynthesizer::render(int frame_index) const {
  const SceneConfig& c = config_;
  SyntheticFrame out;
  out.homography = homography(frame_index);
  const float tw = static_cast<float>(template_.cols);
  const float th = static_cast<float>(template_.rows);
  const std::vector<cv::Point2f> corners{{0.f, 0.f}, {tw, 0.f}, {tw, th}, {0.f, th}};
  std::vector<cv::Point2f> projected;
  cv::perspectiveTransform(corners, projected, cv::Matx33d(out.homography));
  for (int i = 0; i < 4; ++i) out.corners[i] = projected[i];

  const double gain =
      1.0 + c.illumination_amplitude *
                std::sin(kTwoPi * frame_index / std::max(1, c.illumination_period_frames));

  cv::Mat frame;
  background_.convertTo(frame, CV_8UC3, gain);
  cv::Mat warped;
  cv::warpPerspective(template_, warped, out.homography, c.frame_size, cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT);
  out.target_mask = cv::Mat::zeros(c.frame_size, CV_8U);
  std::vector<cv::Point> poly;
  for (const cv::Point2f& p : projected) poly.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::fillConvexPoly(out.target_mask, poly, cv::Scalar(255), cv::LINE_8);
  cv::Mat warped_lit;
  warped.convertTo(warped_lit, CV_8UC3, gain);
  warped_lit.copyTo(frame, out.target_mask);

  // A target that never moves is background to any background model.
  const bool target_moves = c.target_motion_px != 0.0 || c.target_rotation_deg != 0.0 ||
                            c.target_scale_swing != 0.0 || c.target_perspective != 0.0;
  out.foreground_mask =
      target_moves ? out.target_mask.clone() : cv::Mat::zeros(c.frame_size, CV_8U);
  const float fw = static_cast<float>(c.frame_size.width);
  const float fh = static_cast<float>(c.frame_size.height);
  for (const Distractor& d : distractors_) {
    const float t = static_cast<float>(frame_index);
    const cv::Point2f top_left(bounce(d.start.x + d.velocity.x * t, fw - d.size.width),
                               bounce(d.start.y + d.velocity.y * t, fh - d.size.height));
    const cv::Rect box(cvRound(top_left.x), cvRound(top_left.y), cvRound(d.size.width),
                       cvRound(d.size.height));
    const cv::Point center(box.x + box.width / 2, box.y + box.height / 2);
    for (cv::Mat* target : {&frame, &out.foreground_mask}) {
      const cv::Scalar color = target == &frame ? d.color : cv::Scalar(255);
      switch (d.shape) {
        case 0:
          cv::circle(*target, center, std::min(box.width, box.height) / 2, color, cv::FILLED);
          break;
        case 1:
          cv::rectangle(*target, box, color, cv::FILLED);
          break;
        default:
          cv::ellipse(*target, center, cv::Size(box.width / 2, box.height / 2), 30.0, 0.0, 360.0,
                      color, cv::FILLED);
          break;
      }
    }
    out.distractor_boxes.push_back(box & cv::Rect(0, 0, c.frame_size.width, c.frame_size.height));
  }

  if (c.noise_sigma > 0.0) {
    cv::RNG rng(c.seed * 0xD1B54A32D192ED03ULL + static_cast<std::uint64_t>(frame_index) * 7919 +
                1);
    cv::Mat noise(c.frame_size, CV_16SC3);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(c.noise_sigma));
    cv::Mat frame_s;
    frame.convertTo(frame_s, CV_16SC3);
    frame_s += noise;
    frame_s.convertTo(frame, CV_8UC3);
  }
  out.image = frame;
  return out;
}

SyntheticFrameSource::SyntheticFrameSource(const SceneSynthesizer& synthesizer, int frame_count,
                                           double fps)
    : synthesizer_(synthesizer), frame_count_(frame_count), fps_(fps > 0.0 ? fps : 30.0) {}

bool SyntheticFrameSource::read(cv::Mat& frame) {
  if (next_ >= frame_count_) {
    frame.release();
    return false;
  }
  last_ = synthesizer_.render(next_);
  frame = last_.image;
  seq_ = static_cast<std::uint64_t>(next_++);
  stamp_ = std::chrono::system_clock::now();
  return true;
}

}  // namespace relay::perception
