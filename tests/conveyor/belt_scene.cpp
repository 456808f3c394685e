#include "belt_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace relay::conveyor::test {
namespace {

// Gray texture of a given peak amplitude around zero: blurred uniform noise, renormalized.
cv::Mat texture(cv::Size size, double amplitude, double blur_sigma, cv::RNG& rng) {
  cv::Mat t(size, CV_32F);
  rng.fill(t, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::GaussianBlur(t, t, cv::Size(0, 0), blur_sigma);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(t, &lo, &hi);
  const double peak = std::max(std::abs(lo), std::abs(hi));
  t *= peak > 0.0 ? amplitude / peak : 0.0;
  return t;
}

cv::Mat tinted(const cv::Mat& gray_offset, const cv::Scalar& base_bgr) {
  cv::Mat planes[3];
  for (int c = 0; c < 3; ++c) planes[c] = gray_offset + base_bgr[c];
  cv::Mat merged, out;
  cv::merge(planes, 3, merged);
  merged.convertTo(out, CV_8UC3);
  return out;
}

constexpr int kNoiseFrames = 5;

}  // namespace

double part_side_px_for_width(int width_px) {
  return 20.0 * 1.36 * width_px / 640.0;
}

BeltScene::BeltScene(BeltSceneConfig config) : config_(std::move(config)) {
  const cv::Size fs = config_.frame_size;
  if (fs.width < 32 || fs.height < 24) throw std::invalid_argument("BeltScene: frame too small");
  side_px_ = config_.part_side_px > 0.0 ? config_.part_side_px : part_side_px_for_width(fs.width);
  const int top = static_cast<int>(std::lround(config_.belt_top * fs.height));
  const int bottom = static_cast<int>(std::lround(config_.belt_bottom * fs.height));
  belt_rows_ = cv::Rect(0, top, fs.width, bottom - top);
  const double scale = fs.width / 640.0;
  cv::RNG rng(config_.seed);
  surround_ = tinted(texture(fs, config_.surround_texture_amplitude, 2.0 * scale, rng),
                     config_.surround_bgr);
  const int travel =
      config_.belt_texture_moves
          ? static_cast<int>(std::ceil(config_.belt_speed_px_s * config_.duration_s)) + 4
          : 4;
  belt_texture_ = tinted(texture(cv::Size(fs.width + travel, belt_rows_.height),
                                 config_.belt_texture_amplitude, 1.5 * scale, rng),
                         config_.belt_bgr);
  if (config_.noise_sigma > 0.0) {
    for (int i = 0; i < kNoiseFrames; ++i) {
      cv::Mat noise(fs, CV_32FC3);
      rng.fill(noise, cv::RNG::NORMAL, 0.0, config_.noise_sigma);
      noise_.emplace_back();
      noise.convertTo(noise_.back(), CV_16SC3);
    }
  }
}

SceneFrame BeltScene::render(int frame_index) const {
  SceneFrame out;
  out.time_s = time_of(frame_index);
  const double t = out.time_s;
  cv::Mat image8 = surround_.clone();

  // The belt moves +u: the texture under column u at time t is the one that was at u - s.
  const double shift_px = config_.belt_texture_moves ? config_.belt_speed_px_s * t : 0.0;
  const double x0 = (belt_texture_.cols - belt_rows_.width - 2) - shift_px;
  if (x0 < 0.0) throw std::out_of_range("BeltScene: frame beyond the configured duration");
  cv::Mat belt;
  cv::getRectSubPix(belt_texture_, belt_rows_.size(),
                    cv::Point2f(static_cast<float>(x0 + (belt_rows_.width - 1) / 2.0),
                                static_cast<float>((belt_rows_.height - 1) / 2.0)),
                    belt);
  belt.copyTo(image8(belt_rows_));

  constexpr int kShift = 8;  // sub-pixel vertices for fillConvexPoly
  const double unit = 1 << kShift;
  for (std::size_t i = 0; i < config_.parts.size(); ++i) {
    const ScenePart& p = config_.parts[i];
    if (t < p.visible_from_s || t > p.visible_until_s) continue;
    if (std::find(p.hidden_frames.begin(), p.hidden_frames.end(), frame_index) !=
        p.hidden_frames.end()) {
      continue;
    }
    const double side = p.side_px > 0.0 ? p.side_px : side_px_;
    const double centre_u = p.u_px_at_zero + config_.belt_speed_px_s * t;
    const double centre_v = p.v_px;
    if (centre_u + side < 0.0 || centre_u - side > image8.cols - 1) continue;
    const double a = p.angle_deg * std::numbers::pi / 180.0;
    const double c = std::cos(a), s = std::sin(a);
    std::array<cv::Point, 4> corners;
    bool whole = true;
    const std::array<std::array<double, 2>, 4> unit_square = {
        {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}}};
    for (std::size_t k = 0; k < 4; ++k) {
      const double dx = unit_square[k][0] * side;
      const double dy = unit_square[k][1] * side;
      const double x = centre_u + dx * c - dy * s;
      const double y = centre_v + dx * s + dy * c;
      whole = whole && x >= 0.0 && y >= 0.0 && x <= image8.cols - 1 && y <= image8.rows - 1;
      corners[k] = cv::Point(static_cast<int>(std::lround(x * unit)),
                             static_cast<int>(std::lround(y * unit)));
    }
    // Anti-aliased edges, as a lens blurs them; OpenCV blends them on 8-bit images only.
    cv::fillConvexPoly(image8, corners.data(), 4, p.bgr, cv::LINE_AA, kShift);
    out.parts.push_back({i, centre_u, centre_v, p.angle_deg, whole});
  }

  const double gain = 1.0 + config_.brightness_gain_per_s * t;
  if (noise_.empty()) {
    image8.convertTo(out.image, CV_8UC3, gain);
  } else {
    cv::Mat image16;
    image8.convertTo(image16, CV_16SC3, gain);
    image16 += noise_[static_cast<std::size_t>(frame_index) % noise_.size()];
    image16.convertTo(out.image, CV_8UC3);
  }
  return out;
}

}  // namespace relay::conveyor::test
