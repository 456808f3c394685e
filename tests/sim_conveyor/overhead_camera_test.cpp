#include "relay/sim_conveyor/overhead_camera.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/bgsegm.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "relay/sim_conveyor/belt_world.hpp"

namespace relay::sim_conveyor {
namespace {

const std::pair<int, int> kResolutions[] = {{320, 240}, {640, 480}, {1280, 720}};

ConveyorScenario at_resolution(int w, int h, ConveyorScenario s = {}) {
  s.camera.width_px = w;
  s.camera.height_px = h;
  return s;
}

// Light that does not change: drift, steps, flicker and offset off.
ConveyorScenario steady_light(ConveyorScenario s = {}) {
  s.light.drift_fraction = 0.0;
  s.light.offset_grey = 0.0;
  s.light.step_mean_interval_s = 0.0;
  s.light.flicker_fraction = 0.0;
  return s;
}

// A table patch clear of the belt, bin and base in every view (x 15..75 mm, y 200..240 mm).
cv::Rect table_patch(const OverheadCamera& camera) {
  const double k = camera.px_per_mm();
  return {static_cast<int>(15 * k), static_cast<int>(200 * k), static_cast<int>(60 * k),
          static_cast<int>(40 * k)};
}

double patch_mean(const cv::Mat& frame, const cv::Rect& patch) {
  const cv::Scalar m = cv::mean(frame(patch));
  return (m[0] + m[1] + m[2]) / 3.0;
}

struct Measured {
  cv::Point2d centroid;  // frame pixels
  double pixels = 0.0;   // the part's area in pixels, from the coverage
  bool touches_edge = false;
};

// A part from the frames with and without it, looked at within `roi`: the part's lit colour is
// the median of the pixels that differ most (its interior), and a pixel's coverage is its
// difference over the difference that colour would make there (the frame without the part
// shows what lies under it), so a part coloured like the belt is measured as well as a red one
// although the belt's texture moves its contrast by half from pixel to pixel. The centroid is
// coverage-weighted: a binary mask would round each edge to whole pixels and move the centroid
// of a square along the axes by up to half a pixel.
Measured measure_part(const cv::Mat& with, const cv::Mat& without, const cv::Rect& roi) {
  cv::Mat w, wo;
  with(roi).convertTo(w, CV_32FC3);
  without(roi).convertTo(wo, CV_32FC3);
  const cv::Mat diff = w - wo;
  cv::Mat strength(diff.size(), CV_32F);
  for (int r = 0; r < diff.rows; ++r) {
    for (int c = 0; c < diff.cols; ++c) {
      const cv::Vec3f d = diff.at<cv::Vec3f>(r, c);
      strength.at<float>(r, c) = std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2]);
    }
  }
  double strongest = 0.0;
  cv::minMaxLoc(strength, nullptr, &strongest);
  Measured m;
  if (strongest <= 0.0) return m;
  std::vector<float> interior[3];
  for (int r = 0; r < diff.rows; ++r) {
    for (int c = 0; c < diff.cols; ++c) {
      if (strength.at<float>(r, c) < 0.7 * strongest) continue;
      for (int k = 0; k < 3; ++k) interior[k].push_back(w.at<cv::Vec3f>(r, c)[k]);
    }
  }
  cv::Vec3f lit;
  for (int k = 0; k < 3; ++k) {
    auto mid = interior[k].begin() + static_cast<std::ptrdiff_t>(interior[k].size() / 2);
    std::nth_element(interior[k].begin(), mid, interior[k].end());
    lit[k] = *mid;
  }
  cv::Mat cover(diff.size(), CV_32F, cv::Scalar(0));
  std::vector<cv::Point> half_covered;
  for (int r = 0; r < diff.rows; ++r) {
    for (int c = 0; c < diff.cols; ++c) {
      if (strength.at<float>(r, c) <= 0.0f) continue;
      const cv::Vec3f full = lit - wo.at<cv::Vec3f>(r, c);
      const double full_sq = full.dot(full);
      if (full_sq < 1e-6) continue;
      cover.at<float>(r, c) =
          static_cast<float>(std::clamp(diff.at<cv::Vec3f>(r, c).dot(full) / full_sq, 0.0, 1.0));
      if (cover.at<float>(r, c) >= 0.5f) half_covered.emplace_back(c, r);
    }
  }
  if (half_covered.empty()) return m;
  // Where the belt under the part is nearly the part's colour the ratio above is noise; the
  // part is convex, so everything two pixels inside the hull of its half-covered pixels is part.
  std::vector<cv::Point> hull;
  cv::convexHull(half_covered, hull);
  cv::Mat inside = cv::Mat::zeros(diff.size(), CV_8U);
  cv::fillConvexPoly(inside, hull, 255);
  cv::erode(inside, inside, cv::Mat::ones(5, 5, CV_8U));
  cover.setTo(1.0f, inside);
  double sum = 0.0, sum_u = 0.0, sum_v = 0.0;
  for (int r = 0; r < diff.rows; ++r) {
    for (int c = 0; c < diff.cols; ++c) {
      const double k = cover.at<float>(r, c);
      sum += k;
      sum_u += k * (roi.x + c);
      sum_v += k * (roi.y + r);
      const bool at_edge = roi.x + c == 0 || roi.x + c == with.cols - 1;
      m.touches_edge = m.touches_edge || (at_edge && k >= 0.5);
    }
  }
  m.pixels = sum;
  if (sum > 0.0) m.centroid = {sum_u / sum, sum_v / sum};
  return m;
}

// Round a part's truth, a part's size and more each way, clipped to the frame.
cv::Rect around(const PartInFrame& p, double size_px, const cv::Size& frame) {
  const int reach = static_cast<int>(std::ceil(size_px)) + 3;
  const cv::Rect box(static_cast<int>(p.u_px) - reach, static_cast<int>(p.v_px) - reach,
                     2 * reach + 1, 2 * reach + 1);
  return box & cv::Rect(0, 0, frame.width, frame.height);
}

TEST(OverheadCamera, FramesHaveTheConfiguredSizeAndScale) {
  for (const auto& [w, h] : kResolutions) {
    const ConveyorScenario s = at_resolution(w, h);
    BeltWorld world(s);
    OverheadCamera camera(s);
    const RenderedFrame frame = camera.render(world, 0.0);
    EXPECT_EQ(frame.image.cols, w);
    EXPECT_EQ(frame.image.rows, h);
    EXPECT_EQ(frame.image.type(), CV_8UC3);
    EXPECT_DOUBLE_EQ(camera.px_per_mm(), 1.36 * w / 640.0);
    EXPECT_DOUBLE_EQ(frame.truth.px_per_mm, camera.px_per_mm());
  }
}

TEST(OverheadCamera, TheSameSeedGivesTheSameFrames) {
  ConveyorScenario other;
  other.seed = 99;
  BeltWorld a{ConveyorScenario{}};
  BeltWorld b{ConveyorScenario{}};
  BeltWorld c(other);
  OverheadCamera ca{ConveyorScenario{}};
  OverheadCamera cb{ConveyorScenario{}};
  OverheadCamera cc(other);
  for (int i = 0; i < 40; ++i) {
    a.step(0.5);
    b.step(0.5);
    c.step(0.5);
    const cv::Mat fa = ca.render(a, a.time_s()).image;
    const cv::Mat fb = cb.render(b, b.time_s()).image;
    const cv::Mat fc = cc.render(c, c.time_s()).image;
    ASSERT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_GT(cv::norm(fa, fc, cv::NORM_L1), 0.0);
  }
  // A frame rendered again at the same time is the same frame.
  EXPECT_EQ(cv::norm(ca.render(a, 7.0).image, ca.render(a, 7.0).image, cv::NORM_INF), 0.0);
}

// The centroid of each part's pixels, measured against a frame of the same world without it,
// is the ground truth's within 0.1 px at every resolution for the colours that stand out from
// the belt (0.15 mm at 320x240, 0.04 mm at 1280x720), and within 0.3 px for the one close to the
// belt's, where the measurement itself is the limit: the belt's mottling leaves pixels under the
// part with hardly any contrast to estimate their coverage from.
TEST(OverheadCamera, RenderedCentroidsMatchTheGroundTruth) {
  for (const auto& [w, h] : kResolutions) {
    const ConveyorScenario s = at_resolution(w, h);
    BeltWorld world(s);
    OverheadCamera camera(s);
    int measured = 0;
    std::vector<bool> colour_seen(s.parts.colours.size(), false);
    double worst_px[2] = {0.0, 0.0};  // distinct colours, colours like the belt's
    while (world.time_s() < 900.0) {
      world.step(3.7);
      const FrameTruth truth = camera.truth(world, world.time_s());
      for (const PartInFrame& p : truth.parts) {
        if (!p.fully_inside) continue;
        BeltWorld without = world;
        ASSERT_TRUE(without.remove_part(p.part.id).has_value());
        const RenderedFrame a = camera.render(world, world.time_s());
        const RenderedFrame b = camera.render(without, world.time_s());
        const double part_px = s.parts.size_mm * camera.px_per_mm();
        const Measured m = measure_part(a.image, b.image, around(p, part_px, a.image.size()));
        const Bgr belt = s.belt.colour;
        const int contrast = std::abs(p.part.colour.b - belt.b) +
                             std::abs(p.part.colour.g - belt.g) +
                             std::abs(p.part.colour.r - belt.r);
        const bool like_belt = contrast < 60;
        // The coverage adds up to the square's area.
        EXPECT_NEAR(m.pixels, part_px * part_px, (like_belt ? 0.06 : 0.03) * part_px * part_px)
            << w << "x" << h;
        const double error = std::hypot(m.centroid.x - p.u_px, m.centroid.y - p.v_px);
        worst_px[like_belt] = std::max(worst_px[like_belt], error);
        EXPECT_LT(error, like_belt ? 0.3 : 0.1)
            << w << "x" << h << " part " << p.part.id << " colour "
            << s.parts.colours[p.part.colour_index].name << " at (" << p.u_px << ", " << p.v_px
            << ") measured (" << m.centroid.x << ", " << m.centroid.y << ")";
        colour_seen[p.part.colour_index] = true;
        ++measured;
      }
      if (measured >= 40 &&
          std::all_of(colour_seen.begin(), colour_seen.end(), [](bool seen) { return seen; })) {
        break;
      }
    }
    EXPECT_GE(measured, 40) << w << "x" << h;
    for (std::size_t i = 0; i < colour_seen.size(); ++i) {
      EXPECT_TRUE(colour_seen[i]) << s.parts.colours[i].name << " never measured";
    }
    std::printf("[ info ] %dx%d: %d parts, worst centroid error %.3f px (%.3f px like the belt)\n",
                w, h, measured, worst_px[0], worst_px[1]);
  }
}

TEST(OverheadCamera, APartAtTheEdgeIsVisibleButNotFullyInside) {
  for (const auto& [w, h] : kResolutions) {
    const ConveyorScenario s = at_resolution(w, h);
    BeltWorld world(s);
    OverheadCamera camera(s);
    bool seen_entering = false;
    bool seen_hidden = false;
    while (world.time_s() < 600.0 && !(seen_entering && seen_hidden)) {
      world.step(0.2);
      const FrameTruth truth = camera.truth(world, world.time_s());
      for (const PartInFrame& p : truth.parts) {
        const bool entering = p.visible && !p.fully_inside && p.part.x_mm < 100.0;
        const bool hidden = !p.visible && p.part.x_mm < 0.0;
        if (!entering && !hidden) continue;
        BeltWorld without = world;
        without.remove_part(p.part.id);
        const cv::Mat a = camera.render(world, world.time_s()).image;
        const cv::Mat b = camera.render(without, world.time_s()).image;
        if (entering) {
          const double part_px = s.parts.size_mm * camera.px_per_mm();
          EXPECT_TRUE(measure_part(a, b, around(p, part_px, a.size())).touches_edge)
              << "x " << p.part.x_mm;
          seen_entering = true;
        } else {
          EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "an invisible part was drawn";
          seen_hidden = true;
        }
      }
    }
    EXPECT_TRUE(seen_entering && seen_hidden) << w << "x" << h;
  }
}

// Mean absolute difference between `after` and `before` moved right by shift_px (bilinear),
// over the columns both cover.
double residual_after_shift(const cv::Mat& before, const cv::Mat& after, double shift_px) {
  const cv::Matx23d move(1, 0, shift_px, 0, 1, 0);
  cv::Mat moved;
  cv::warpAffine(before, moved, move, before.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const int from = static_cast<int>(std::ceil(shift_px)) + 4;
  const cv::Rect common(from, 0, before.cols - from, before.rows);
  cv::Mat diff;
  cv::absdiff(moved(common), after(common), diff);
  return cv::mean(diff)[0];
}

TEST(OverheadCamera, TheBeltTextureMovesWithTheBelt) {
  // Without noise and with steady light, the belt band of a later frame is the earlier one
  // moved right by the belt's travel times px_per_mm: of the shifts around it in steps of
  // 0.05 px, the one that matches best is within 0.1 px of it.
  for (const auto& [w, h] : kResolutions) {
    ConveyorScenario s = steady_light(at_resolution(w, h));
    s.camera.noise_stddev_grey = 0.0;
    s.light.vignetting_fraction = 0.0;
    s.parts.mean_interval_s = 1e6;  // an empty belt for the first hour, all but surely
    BeltWorld world(s);
    OverheadCamera camera(s);
    world.step(1.0);
    const double k = camera.px_per_mm();
    const cv::Rect band(0, static_cast<int>(std::ceil(s.belt.y_min_mm * k)), w,
                        static_cast<int>((s.belt.y_max_mm - s.belt.y_min_mm) * k) - 2);
    for (int i = 0; i < 4; ++i) {
      ASSERT_TRUE(world.parts().empty());
      const double travel0 = world.belt_travel_mm();
      cv::Mat before, after;
      camera.render(world, world.time_s()).image(band).convertTo(before, CV_32FC3);
      world.step(0.37 + 0.11 * i);
      camera.render(world, world.time_s()).image(band).convertTo(after, CV_32FC3);
      const double shift_px = (world.belt_travel_mm() - travel0) * k;
      double best_offset = 0.0;
      double best = 1e9;
      for (int j = -30; j <= 30; ++j) {
        const double residual = residual_after_shift(before, after, shift_px + 0.05 * j);
        if (residual < best) {
          best = residual;
          best_offset = 0.05 * j;
        }
      }
      EXPECT_NEAR(best_offset, 0.0, 0.1) << w << "x" << h << " shift " << shift_px;
      EXPECT_LT(best, 1.0) << w << "x" << h;
    }
  }
}

TEST(OverheadCamera, TheLightDriftsAsConfigured) {
  ConveyorScenario s = steady_light();
  s.light.drift_fraction = 0.08;
  s.light.drift_period_s = 40.0;
  s.camera.noise_stddev_grey = 0.0;
  BeltWorld world(s);
  OverheadCamera camera(s);
  const cv::Rect patch = table_patch(camera);
  const double reference = patch_mean(camera.render(world, 0.0).image, patch);
  const double reference_gain = camera.lighting().at(0.0).gain;
  double lowest = 1e9;
  double highest = 0.0;
  for (int i = 0; i < 80; ++i) {
    const double t = 0.5 * i;
    const RenderedFrame frame = camera.render(world, t);
    const double mean = patch_mean(frame.image, patch);
    // The table's brightness follows the gain the truth reports.
    EXPECT_NEAR(mean / reference, frame.truth.light.gain / reference_gain, 0.002) << "t " << t;
    lowest = std::min(lowest, mean);
    highest = std::max(highest, mean);
  }
  // Over one period the table swings by the configured +-8 %.
  EXPECT_NEAR(highest / lowest, 1.08 / 0.92, 0.01);
}

TEST(OverheadCamera, TheLampStepsTheLightAsConfigured) {
  ConveyorScenario s = steady_light();
  s.light.step_mean_interval_s = 20.0;
  s.light.step_fraction = 0.25;
  s.camera.noise_stddev_grey = 0.0;
  BeltWorld world(s);
  OverheadCamera camera(s);
  const cv::Rect patch = table_patch(camera);
  const std::vector<double> switches = camera.lighting().switch_times_until(200.0);
  ASSERT_GE(switches.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const double t = switches[i];
    const double before = patch_mean(camera.render(world, t - 0.01).image, patch);
    const double after = patch_mean(camera.render(world, t + 0.01).image, patch);
    // The lamp starts off: the first switch turns it on, the next off, ...
    const double expected = i % 2 == 0 ? 1.25 : 1.0 / 1.25;
    EXPECT_NEAR(after / before, expected, 0.005) << "switch " << i << " at " << t;
    EXPECT_EQ(camera.lighting().at(t + 0.01).lamp_on, i % 2 == 0);
  }
  // Between the switches the light holds still.
  const double t = (switches[0] + switches[1]) / 2.0;
  EXPECT_EQ(
      cv::norm(camera.render(world, t).image, camera.render(world, t + 0.5).image, cv::NORM_INF),
      0.0);
}

TEST(OverheadCamera, TheOffsetDriftsAsConfigured) {
  ConveyorScenario s = steady_light();
  s.light.offset_grey = 10.0;
  s.light.offset_period_s = 30.0;
  s.camera.noise_stddev_grey = 0.0;
  BeltWorld world(s);
  OverheadCamera camera(s);
  const cv::Rect patch = table_patch(camera);
  const RenderedFrame first = camera.render(world, 0.0);
  double lowest = 1e9;
  double highest = -1e9;
  for (int i = 1; i < 60; ++i) {
    const RenderedFrame frame = camera.render(world, 0.5 * i);
    const double shift = patch_mean(frame.image, patch) - patch_mean(first.image, patch);
    EXPECT_NEAR(shift, frame.truth.light.offset_grey - first.truth.light.offset_grey, 0.05);
    lowest = std::min(lowest, frame.truth.light.offset_grey);
    highest = std::max(highest, frame.truth.light.offset_grey);
  }
  EXPECT_NEAR(highest - lowest, 20.0, 0.2);
}

TEST(OverheadCamera, SensorNoiseHasTheConfiguredDeviation) {
  for (const double sigma : {0.0, 2.0, 5.0}) {
    ConveyorScenario s = steady_light();
    s.camera.noise_stddev_grey = sigma;
    BeltWorld world(s);
    OverheadCamera camera(s);
    // The same scene at two times: only the noise differs.
    const cv::Mat a = camera.render(world, 1.0).image;
    const cv::Mat b = camera.render(world, 2.0).image;
    cv::Mat diff;
    cv::subtract(a, b, diff, cv::noArray(), CV_32F);
    cv::Scalar mean, stddev;
    cv::meanStdDev(diff.reshape(1), mean, stddev);
    if (sigma == 0.0) {
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
      continue;
    }
    // Each frame rounds its values: the difference of two holds 2 sigma^2 + 2 / 12.
    const double measured = std::sqrt(std::max(0.0, stddev[0] * stddev[0] / 2.0 - 1.0 / 12.0));
    EXPECT_NEAR(measured, sigma, 0.03 * sigma) << "sigma " << sigma;
    EXPECT_NEAR(mean[0], 0.0, 0.02);
    // Noise is independent from pixel to pixel: neighbours' differences are uncorrelated.
    cv::Mat flat = diff.reshape(1, 1);
    const cv::Mat left = flat.colRange(0, flat.cols - 3);
    const cv::Mat right = flat.colRange(3, flat.cols);
    const double corr = left.dot(right) / std::sqrt(left.dot(left) * right.dot(right));
    EXPECT_LT(std::abs(corr), 0.01);
  }
}

// What the host's perception will run: a Gaussian mixture per pixel with K = 3 (OpenCV's
// bgsegm MOG, its default parameters otherwise). Trained on the empty moving belt, it keeps the
// belt as background (the texture's sub-pixel motion is not foreground), and then finds the
// parts that stand out from the belt; the one coloured like the belt it finds far less of, which
// is the work that part is there to give the host.
TEST(OverheadCamera, AGaussianMixtureSeesTheMovingBeltAsBackgroundAndThePartsAsForeground) {
  ConveyorScenario s;
  s.parts.colours = {s.parts.colours.front(), s.parts.colours.back()};  // red and belt grey
  BeltWorld world(s);
  OverheadCamera camera(s);
  auto mog = cv::bgsegm::createBackgroundSubtractorMOG(200, 3, 0.7, 0);
  const double k = camera.px_per_mm();
  const cv::Rect band(0, static_cast<int>((s.belt.y_min_mm + 1.0) * k), s.camera.width_px,
                      static_cast<int>((s.belt.y_max_mm - s.belt.y_min_mm - 2.0) * k));
  cv::Mat mask;
  constexpr double kDt = 1.0 / 15.0;
  double worst_fraction = 0.0;
  for (int i = 0; i < 150; ++i) {
    world.step(kDt);
    while (!world.parts().empty()) world.remove_part(world.parts().front().id);
    mog->apply(camera.render(world, world.time_s()).image, mask);
    if (i >= 75) {
      const double fraction = cv::countNonZero(mask(band)) / static_cast<double>(band.area());
      worst_fraction = std::max(worst_fraction, fraction);
    }
  }
  EXPECT_LT(worst_fraction, 0.01) << "the moving belt reads as foreground";

  // Now let parts come.
  std::vector<double> found[2];  // distinct colours, colours like the belt's
  for (int i = 0; i < 15 * 60; ++i) {
    world.step(kDt);
    const RenderedFrame frame = camera.render(world, world.time_s());
    mog->apply(frame.image, mask);
    if (i % 15 != 0) continue;
    cv::Mat parts_mask = cv::Mat::zeros(mask.size(), CV_8U);
    for (const PartInFrame& p : frame.truth.parts) {
      if (!p.visible) continue;
      const double side = s.parts.size_mm * k - 2.0;  // a pixel inside the edge
      const cv::RotatedRect footprint(
          cv::Point2f(static_cast<float>(p.u_px), static_cast<float>(p.v_px)),
          cv::Size2f(static_cast<float>(side), static_cast<float>(side)),
          static_cast<float>(p.part.orientation_deg));
      cv::Point2f corners[4];
      footprint.points(corners);
      const std::vector<cv::Point> polygon(corners, corners + 4);
      cv::Mat one = cv::Mat::zeros(mask.size(), CV_8U);
      cv::fillConvexPoly(one, polygon, 255);
      parts_mask |= one;
      if (!p.fully_inside) continue;
      const Bgr belt = s.belt.colour;
      const int contrast = std::abs(p.part.colour.b - belt.b) + std::abs(p.part.colour.g - belt.g) +
                           std::abs(p.part.colour.r - belt.r);
      const double inside =
          cv::countNonZero(mask & one) / static_cast<double>(cv::countNonZero(one));
      found[contrast < 60].push_back(inside);
      if (contrast >= 60) {
        EXPECT_GT(inside, 0.6) << "part " << p.part.id << " colour "
                               << s.parts.colours[p.part.colour_index].name;
      }
    }
    // Away from the parts (and a part's length either side of them), the belt stays background.
    cv::Mat wake;
    cv::dilate(parts_mask, wake,
               cv::Mat::ones(1, static_cast<int>(3 * s.parts.size_mm * k), CV_8U));
    const cv::Mat belt_only = mask(band) & ~wake(band);
    EXPECT_LT(cv::countNonZero(belt_only) / static_cast<double>(band.area()), 0.01);
  }
  ASSERT_GE(found[0].size(), 5u);
  ASSERT_GE(found[1].size(), 1u);
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  };
  EXPECT_LT(mean(found[1]), 0.5 * mean(found[0]));
  std::printf("[ info ] MOG K=3 finds %.0f %% of distinct parts, %.0f %% of belt-grey ones\n",
              100.0 * mean(found[0]), 100.0 * mean(found[1]));
}

}  // namespace
}  // namespace relay::sim_conveyor
