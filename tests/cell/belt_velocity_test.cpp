#include "relay/cell/belt_velocity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "non_finite.hpp"

namespace relay::cell {
namespace {

using test::kNaN;

std::vector<TrackSample> straight_track(PlanePoint start, PlaneVelocity velocity, double t0_s,
                                        double period_s, int count) {
  std::vector<TrackSample> samples;
  for (int i = 0; i < count; ++i) {
    const double t_s = t0_s + period_s * i;
    const double dt_s = t_s - t0_s;
    samples.push_back(
        {t_s, {start.x_mm + velocity.vx_mm_s * dt_s, start.y_mm + velocity.vy_mm_s * dt_s}});
  }
  return samples;
}

TEST(BeltVelocity, NoiseFreeTrackIsRecoveredExactly) {
  const PlaneVelocity truth{16.99, -0.4};
  const auto samples = straight_track({60.0, 88.0}, truth, 3.0, 1.0 / 30.0, 45);
  const auto fit = fit_belt_velocity(samples);
  ASSERT_TRUE(fit.has_value()) << fit.error().message;
  EXPECT_NEAR(fit->motion.velocity.vx_mm_s, truth.vx_mm_s, 1e-9);
  EXPECT_NEAR(fit->motion.velocity.vy_mm_s, truth.vy_mm_s, 1e-9);
  EXPECT_NEAR(fit->speed_mm_s, std::hypot(16.99, 0.4), 1e-9);
  EXPECT_NEAR(fit->rms_residual_mm, 0.0, 1e-9);
  EXPECT_EQ(fit->sample_count, 45u);
  const PlanePoint at = fit->position_at(3.0 + 2.0);
  EXPECT_NEAR(at.x_mm, 60.0 + 2.0 * 16.99, 1e-9);
  EXPECT_NEAR(at.y_mm, 88.0 - 2.0 * 0.4, 1e-9);
}

TEST(BeltVelocity, EpochTimestampsKeepTheirPrecision) {
  const PlaneVelocity truth{16.99, 0.0};
  const auto samples = straight_track({10.0, 88.0}, truth, 1.7e9, 1.0 / 30.0, 30);
  const auto fit = fit_belt_velocity(samples);
  ASSERT_TRUE(fit.has_value());
  // 1.7e9 s carries about 2e-7 s of rounding per timestamp, ~4e-6 mm/s on a 1 s track.
  EXPECT_NEAR(fit->motion.velocity.vx_mm_s, truth.vx_mm_s, 1e-4);
  EXPECT_NEAR(fit->position_at(1.7e9).x_mm, 10.0, 1e-4);
}

TEST(BeltVelocity, OrderOfSamplesDoesNotMatter) {
  auto samples = straight_track({60.0, 88.0}, {12.0, 1.0}, 0.0, 0.1, 10);
  samples[3].position.x_mm += 0.7;
  const auto in_order = fit_belt_velocity(samples);
  std::swap(samples[0], samples[9]);
  std::swap(samples[2], samples[5]);
  const auto shuffled = fit_belt_velocity(samples);
  ASSERT_TRUE(in_order.has_value() && shuffled.has_value());
  EXPECT_NEAR(in_order->motion.velocity.vx_mm_s, shuffled->motion.velocity.vx_mm_s, 1e-12);
  EXPECT_NEAR(in_order->rms_residual_mm, shuffled->rms_residual_mm, 1e-12);
  EXPECT_GT(in_order->rms_residual_mm, 0.0);
}

TEST(BeltVelocity, TwoSamplesGiveTheirDifference) {
  const std::vector<TrackSample> samples{{1.0, {10.0, 5.0}}, {3.0, {44.0, 6.0}}};
  const auto fit = fit_belt_velocity(samples);
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->motion.velocity.vx_mm_s, 17.0, 1e-12);
  EXPECT_NEAR(fit->motion.velocity.vy_mm_s, 0.5, 1e-12);
  EXPECT_NEAR(fit->rms_residual_mm, 0.0, 1e-12);
}

// Gaussian noise on every coordinate: the estimate is unbiased, its spread is the least-squares
// sigma / sqrt(sum (t - mean t)^2), and the RMS residual estimates the noise. A two-point
// difference of the first and last frame over the same track is sqrt(2)-ish worse at best; of
// two consecutive frames, far worse.
TEST(BeltVelocity, NoisyTracksAreUnbiasedWithTheLeastSquaresSpread) {
  const PlaneVelocity truth{16.99, 0.25};
  const double sigma_mm = 0.6;
  const int frames = 40;
  const double period_s = 0.2;
  std::mt19937 rng(20240611);
  std::normal_distribution<double> noise(0.0, sigma_mm);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);

  const int trials = 400;
  double sum_error = 0.0;
  double sum_squared_error = 0.0;
  double sum_squared_consecutive = 0.0;
  double sum_rms = 0.0;
  double sum_predicted_variance = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<TrackSample> samples;
    for (int i = 0; i < frames; ++i) {
      const double t_s = 100.0 + period_s * i + jitter(rng);  // frame times are not regular
      samples.push_back({t_s,
                         {20.0 + truth.vx_mm_s * (t_s - 100.0) + noise(rng),
                          90.0 + truth.vy_mm_s * (t_s - 100.0) + noise(rng)}});
    }
    double mean_t = 0.0;
    for (const auto& s : samples) mean_t += s.time_s / frames;
    double stt = 0.0;
    for (const auto& s : samples) stt += (s.time_s - mean_t) * (s.time_s - mean_t);
    sum_predicted_variance += sigma_mm * sigma_mm / stt;

    const auto fit = fit_belt_velocity(samples);
    ASSERT_TRUE(fit.has_value());
    const double error = fit->motion.velocity.vx_mm_s - truth.vx_mm_s;
    sum_error += error;
    sum_squared_error += error * error;
    sum_rms += fit->rms_residual_mm;
    const double consecutive = (samples[21].position.x_mm - samples[20].position.x_mm) /
                               (samples[21].time_s - samples[20].time_s);
    sum_squared_consecutive += (consecutive - truth.vx_mm_s) * (consecutive - truth.vx_mm_s);
  }
  const double predicted_sd = std::sqrt(sum_predicted_variance / trials);
  const double measured_sd = std::sqrt(sum_squared_error / trials);
  EXPECT_LT(std::abs(sum_error / trials), 4.0 * predicted_sd / std::sqrt(trials));
  EXPECT_NEAR(measured_sd / predicted_sd, 1.0, 0.15);
  // Residuals of a 2-D fit with 2 parameters per axis: E[rms^2] = 2 sigma^2 (n - 2) / n.
  EXPECT_NEAR(sum_rms / trials, sigma_mm * std::sqrt(2.0 * (frames - 2) / frames), 0.05);
  EXPECT_GT(std::sqrt(sum_squared_consecutive / trials), 10.0 * measured_sd);
}

TEST(BeltVelocity, RefusesTooFewSamples) {
  const auto none = fit_belt_velocity({});
  ASSERT_FALSE(none.has_value());
  EXPECT_EQ(none.error().code, CellErrorCode::kTooFewSamples);
  const std::vector<TrackSample> one{{0.0, {1.0, 2.0}}};
  const auto single = fit_belt_velocity(one);
  ASSERT_FALSE(single.has_value());
  EXPECT_EQ(single.error().code, CellErrorCode::kTooFewSamples);
  EXPECT_NE(single.error().message.find("got 1"), std::string::npos) << single.error().message;
}

TEST(BeltVelocity, RefusesSamplesAllAtOneTime) {
  const std::vector<TrackSample> same{{5.0, {1.0, 2.0}}, {5.0, {3.0, 2.0}}, {5.0, {4.0, 2.0}}};
  const auto fit = fit_belt_velocity(same);
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, CellErrorCode::kSameTimes);
}

TEST(BeltVelocity, RefusesNonFiniteSamplesNamingThem) {
  std::vector<TrackSample> samples{{0.0, {1.0, 2.0}}, {1.0, {3.0, 2.0}}, {2.0, {5.0, 2.0}}};
  samples[2].position.y_mm = kNaN;
  auto fit = fit_belt_velocity(samples);
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, CellErrorCode::kNonFinite);
  EXPECT_NE(fit.error().message.find("sample 2"), std::string::npos) << fit.error().message;
  samples[2].position.y_mm = 2.0;
  samples[1].time_s = std::numeric_limits<double>::infinity();
  fit = fit_belt_velocity(samples);
  ASSERT_FALSE(fit.has_value());
  EXPECT_EQ(fit.error().code, CellErrorCode::kNonFinite);
}

}  // namespace
}  // namespace relay::cell
