#include "belt_texture.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "relay/sim_conveyor/rng.hpp"

namespace relay::sim_conveyor {

namespace {

// Unit-deviation noise, smoothed, periodic along the belt so the loop closes without a step.
cv::Mat periodic_noise(int rows, int cols, double sigma_px, Rng& rng) {
  cv::Mat noise(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    auto* row = noise.ptr<float>(r);
    for (int c = 0; c < cols; ++c) row[c] = static_cast<float>(rng.normal());
  }
  const int pad = std::min(cols, static_cast<int>(std::ceil(4.0 * sigma_px)) + 1);
  cv::Mat wrapped;
  cv::copyMakeBorder(noise, wrapped, 0, 0, pad, pad, cv::BORDER_WRAP);
  cv::GaussianBlur(wrapped, wrapped, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REFLECT);
  cv::Mat out = wrapped(cv::Rect(pad, 0, cols, rows)).clone();
  cv::Scalar mean, stddev;
  cv::meanStdDev(out, mean, stddev);
  if (stddev[0] > 0.0) out = (out - mean[0]) / stddev[0];
  return out;
}

}  // namespace

BeltTexture::BeltTexture(const BeltSpec& belt, double px_per_mm, int rows, int width_px,
                         std::uint64_t seed)
    : px_per_mm_(px_per_mm),
      loop_px_(std::max(1, static_cast<int>(std::lround(belt.loop_length_mm * px_per_mm)))),
      width_px_(width_px) {
  rows = std::max(rows, 1);
  Rng rng(stream_seed(seed, Stream::kBeltTexture));
  // Broad mottling and a fine grain, sized in mm; the grain never finer than 0.8 px, which is
  // what keeps sub-pixel shifts smooth at the lowest resolution.
  const cv::Mat mottle = periodic_noise(rows, loop_px_, std::max(1.5, 3.0 * px_per_mm), rng);
  const cv::Mat grain = periodic_noise(rows, loop_px_, std::max(0.8, 0.4 * px_per_mm), rng);
  const float a_mottle = static_cast<float>(0.8 * belt.texture_contrast_grey);
  const float a_grain = static_cast<float>(0.6 * belt.texture_contrast_grey);
  // The joint of the belt, once per loop: a lighter band 3 mm wide across it.
  const double seam_sigma_px = std::max(1.0, 1.5 * px_per_mm);
  const double seam_at_px = loop_px_ / 2.0;

  cv::Mat loop(rows, loop_px_, CV_32FC3);
  const cv::Vec3f base(belt.colour.b, belt.colour.g, belt.colour.r);
  for (int r = 0; r < rows; ++r) {
    auto* out = loop.ptr<cv::Vec3f>(r);
    const auto* m = mottle.ptr<float>(r);
    const auto* g = grain.ptr<float>(r);
    for (int c = 0; c < loop_px_; ++c) {
      const double d = (c - seam_at_px) / seam_sigma_px;
      const float seam = static_cast<float>(belt.seam_contrast_grey * std::exp(-0.5 * d * d));
      const float shade = a_mottle * m[c] + a_grain * g[c] + seam;
      out[c] = base + cv::Vec3f(shade, shade, shade);
    }
  }
  // Enough columns past the loop that a frame's window never wraps inside the array.
  extended_.create(rows, loop_px_ + width_px_ + 1, CV_32FC3);
  for (int c = 0; c < extended_.cols; c += loop_px_) {
    const int n = std::min(loop_px_, extended_.cols - c);
    loop(cv::Rect(0, 0, n, rows)).copyTo(extended_(cv::Rect(c, 0, n, rows)));
  }
}

void BeltTexture::draw(double travel_mm, cv::Mat& out) const {
  // Column u shows the loop at u - shift: between loop columns u - n - 1 (weight f) and u - n
  // (weight 1 - f), which are the extended array's columns o + u and o + u + 1.
  double shift_px = std::fmod(travel_mm * px_per_mm_, static_cast<double>(loop_px_));
  if (shift_px < 0.0) shift_px += loop_px_;
  const int n = std::min(loop_px_ - 1, static_cast<int>(std::floor(shift_px)));
  const double f = shift_px - n;
  const int o = loop_px_ - n - 1;
  const cv::Mat behind = extended_(cv::Rect(o, 0, width_px_, extended_.rows));
  const cv::Mat ahead = extended_(cv::Rect(o + 1, 0, width_px_, extended_.rows));
  cv::addWeighted(ahead, 1.0 - f, behind, f, 0.0, out);
}

}  // namespace relay::sim_conveyor
