#include "surround.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "relay/sim_conveyor/rng.hpp"

namespace relay::sim_conveyor {

namespace {

cv::Vec3f to_vec(Bgr c) {
  return {static_cast<float>(c.b), static_cast<float>(c.g), static_cast<float>(c.r)};
}

// How much of the pixel round `c` lies within [lo, hi].
double overlap(double c, double lo, double hi) {
  return std::max(0.0, std::min(c + 0.5, hi) - std::max(c - 0.5, lo));
}

void blend(cv::Vec3f& pixel, const cv::Vec3f& colour, double cover) {
  pixel += static_cast<float>(cover) * (colour - pixel);
}

// An axis-aligned rectangle in px, exact coverage.
void fill_rect(cv::Mat& img, double u0, double v0, double u1, double v1, cv::Vec3f colour) {
  const int c0 = std::max(0, static_cast<int>(std::floor(u0)));
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(u1)));
  const int r0 = std::max(0, static_cast<int>(std::floor(v0)));
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(v1)));
  for (int r = r0; r <= r1; ++r) {
    const double cover_v = overlap(r, v0, v1);
    if (cover_v <= 0.0) continue;
    auto* row = img.ptr<cv::Vec3f>(r);
    for (int c = c0; c <= c1; ++c) {
      const double cover = cover_v * overlap(c, u0, u1);
      if (cover > 0.0) blend(row[c], colour, cover);
    }
  }
}

// A disc in px; coverage from the distance to the rim, good to a few percent on the rim pixels.
void fill_disc(cv::Mat& img, double cu, double cv_, double radius, cv::Vec3f colour) {
  const int c0 = std::max(0, static_cast<int>(std::floor(cu - radius - 1)));
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(cu + radius + 1)));
  const int r0 = std::max(0, static_cast<int>(std::floor(cv_ - radius - 1)));
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(cv_ + radius + 1)));
  for (int r = r0; r <= r1; ++r) {
    auto* row = img.ptr<cv::Vec3f>(r);
    for (int c = c0; c <= c1; ++c) {
      const double cover = std::clamp(radius - std::hypot(c - cu, r - cv_) + 0.5, 0.0, 1.0);
      if (cover > 0.0) blend(row[c], colour, cover);
    }
  }
}

// Zero-mean, unit-deviation noise smoothed by a Gaussian of (sigma_u, sigma_v) px.
cv::Mat smooth_noise(int rows, int cols, double sigma_u, double sigma_v, Rng& rng) {
  cv::Mat noise(rows, cols, CV_32F);
  for (int r = 0; r < rows; ++r) {
    auto* row = noise.ptr<float>(r);
    for (int c = 0; c < cols; ++c) row[c] = static_cast<float>(rng.normal());
  }
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma_u, sigma_v, cv::BORDER_REFLECT);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noise, mean, stddev);
  if (stddev[0] > 0.0) noise = (noise - mean[0]) / stddev[0];
  return noise;
}

}  // namespace

BeltRows belt_rows(const BeltSpec& belt, double px_per_mm, int height_px) {
  const double top = belt.y_min_mm * px_per_mm;
  const double bottom = belt.y_max_mm * px_per_mm;
  BeltRows rows;
  rows.first_row = std::max(0, static_cast<int>(std::floor(top + 0.5)));
  const int last = std::min(height_px - 1, static_cast<int>(std::ceil(bottom - 0.5)));
  for (int r = rows.first_row; r <= last; ++r) {
    rows.weight.push_back(static_cast<float>(overlap(r, top, bottom)));
  }
  return rows;
}

cv::Mat paint_surround(const ConveyorScenario& s, int width_px, int height_px) {
  const double ppm = px_per_mm(width_px);
  cv::Mat img(height_px, width_px, CV_32FC3);

  // The table: a light top with a faint grain along x and broad blotches, both in mm so every
  // resolution sees the same table.
  Rng rng(stream_seed(s.seed, Stream::kTableTexture));
  const cv::Mat grain = smooth_noise(height_px, width_px, 15.0 * ppm, 0.8 * ppm, rng);
  const cv::Mat blotch = smooth_noise(height_px, width_px, 8.0 * ppm, 8.0 * ppm, rng);
  const cv::Vec3f table = to_vec(s.surround.table_colour);
  for (int r = 0; r < height_px; ++r) {
    auto* out = img.ptr<cv::Vec3f>(r);
    const auto* g = grain.ptr<float>(r);
    const auto* b = blotch.ptr<float>(r);
    for (int c = 0; c < width_px; ++c) {
      const float shade = 3.0f * g[c] + 4.0f * b[c];
      out[c] = table + cv::Vec3f(shade, shade, shade);
    }
  }

  const SurroundSpec& sur = s.surround;
  const BeltSpec& belt = s.belt;
  const double rail_px = sur.rail_width_mm * ppm;
  const double top = belt.y_min_mm * ppm;
  const double bottom = belt.y_max_mm * ppm;
  const double wide = width_px + 2.0;
  fill_rect(img, -2.0, top - rail_px, wide, top, to_vec(sur.rail_colour));
  fill_rect(img, -2.0, bottom, wide, bottom + rail_px, to_vec(sur.rail_colour));
  fill_rect(img, -2.0, top, wide, bottom, to_vec(belt.colour));

  // The bin: its rim in the bin's colour, its floor in the shade of its walls.
  const double bu = sur.bin_centre_mm.x_mm * ppm;
  const double bv = sur.bin_centre_mm.y_mm * ppm;
  const double half_l = sur.bin_length_mm * ppm / 2.0;
  const double half_w = sur.bin_width_mm * ppm / 2.0;
  const double wall = std::min({2.5 * ppm, half_l / 2.0, half_w / 2.0});
  fill_rect(img, bu - half_l, bv - half_w, bu + half_l, bv + half_w, to_vec(sur.bin_colour));
  fill_rect(img, bu - half_l + wall, bv - half_w + wall, bu + half_l - wall, bv + half_w - wall,
            0.55f * to_vec(sur.bin_colour));

  // The robot's base: a mounting plate, the turntable, and the white mark at A.
  const double au = sur.base_centre_mm.x_mm * ppm;
  const double av = sur.base_centre_mm.y_mm * ppm;
  const double radius = sur.base_radius_mm * ppm;
  const cv::Vec3f base = to_vec(sur.base_colour);
  fill_rect(img, au - 1.4 * radius, av - 1.4 * radius, au + 1.4 * radius, av + 1.4 * radius,
            0.5f * (base + table));
  fill_disc(img, au, av, radius, base);
  fill_disc(img, au, av, std::max(1.0, 0.1 * radius), cv::Vec3f(235.0f, 235.0f, 235.0f));
  return img;
}

}  // namespace relay::sim_conveyor
