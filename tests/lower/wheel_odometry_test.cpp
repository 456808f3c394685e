// Dead reckoning from the drives' one-by-one velocity reports.
#include "relay/lower/wheel_odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace relay::lower {
namespace {

using Clock = WheelOdometry::Clock;
using std::chrono::milliseconds;

std::array<double, 4> rpm_for(const Twist& twist) {
  return mecanum::MecanumKinematics{}.inverse(twist)->speeds.motor_rpm;
}

void report_all(WheelOdometry& odometry, const std::array<double, 4>& rpm, Clock::time_point at) {
  for (int wheel = 1; wheel <= 4; ++wheel) {
    odometry.update(wheel, rpm[static_cast<std::size_t>(wheel - 1)], at);
  }
}

TEST(WheelOdometry, ForwardForOneSecondIsTwentyCentimetres) {
  WheelOdometry odometry{mecanum::MecanumKinematics{}};
  const auto rpm = rpm_for({0.2, 0.0, 0.0});
  const Clock::time_point t0{};
  report_all(odometry, rpm, t0);
  ASSERT_TRUE(odometry.twist());
  EXPECT_NEAR(odometry.twist()->vx_mps, 0.2, 1e-9);
  EXPECT_EQ(odometry.pose().x_m, 0.0);  // no time has passed yet
  for (int step = 1; step <= 10; ++step) report_all(odometry, rpm, t0 + milliseconds(100 * step));
  EXPECT_NEAR(odometry.pose().x_m, 0.2, 1e-9);
  EXPECT_NEAR(odometry.pose().y_m, 0.0, 1e-9);
  EXPECT_NEAR(odometry.pose().theta_rad, 0.0, 1e-9);
}

TEST(WheelOdometry, SidewaysAndTurningFollowRep103Signs) {
  WheelOdometry left{mecanum::MecanumKinematics{}};
  report_all(left, rpm_for({0.0, 0.1, 0.0}), Clock::time_point{});
  report_all(left, rpm_for({0.0, 0.1, 0.0}), Clock::time_point{} + milliseconds(2000));
  EXPECT_NEAR(left.pose().y_m, 0.2, 1e-9);  // y left
  EXPECT_NEAR(left.pose().x_m, 0.0, 1e-9);

  WheelOdometry turning{mecanum::MecanumKinematics{}};
  report_all(turning, rpm_for({0.0, 0.0, 0.5}), Clock::time_point{});
  report_all(turning, rpm_for({0.0, 0.0, 0.5}), Clock::time_point{} + milliseconds(1000));
  EXPECT_NEAR(turning.pose().theta_rad, 0.5, 1e-9);  // counter-clockwise positive
}

TEST(WheelOdometry, NothingMovesUntilEveryWheelHasReported) {
  WheelOdometry odometry{mecanum::MecanumKinematics{}};
  const auto rpm = rpm_for({0.2, 0.0, 0.0});
  for (int step = 0; step < 10; ++step) {
    for (int wheel = 1; wheel <= 3; ++wheel) {
      odometry.update(wheel, rpm[static_cast<std::size_t>(wheel - 1)],
                      Clock::time_point{} + milliseconds(100 * step));
    }
  }
  EXPECT_FALSE(odometry.twist());
  EXPECT_EQ(odometry.pose().x_m, 0.0);
}

TEST(WheelOdometry, BadReportsAreIgnored) {
  WheelOdometry odometry{mecanum::MecanumKinematics{}};
  const auto rpm = rpm_for({0.2, 0.0, 0.0});
  report_all(odometry, rpm, Clock::time_point{});
  odometry.update(2, std::numeric_limits<double>::quiet_NaN(), Clock::time_point{});
  odometry.update(0, 500.0, Clock::time_point{});
  odometry.update(5, 500.0, Clock::time_point{});
  // A report older than the last one does not run the clock backwards.
  odometry.update(1, rpm[0], Clock::time_point{} - milliseconds(500));
  report_all(odometry, rpm, Clock::time_point{} + milliseconds(1000));
  EXPECT_NEAR(odometry.pose().x_m, 0.2, 1e-9);
  EXPECT_NEAR(odometry.twist()->vx_mps, 0.2, 1e-9);
}

}  // namespace
}  // namespace relay::lower
