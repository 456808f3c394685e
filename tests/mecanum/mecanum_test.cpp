#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "relay/mecanum/mecanum_kinematics.hpp"
#include "relay/mecanum/odometry.hpp"

namespace relay::mecanum {
namespace {

int sign_of(double value, double tolerance = 1e-9) {
  if (value > tolerance) return 1;
  if (value < -tolerance) return -1;
  return 0;
}

class Table1Row : public ::testing::TestWithParam<MovementMode> {};

TEST_P(Table1Row, InverseOfModeTwistHasTableSigns) {
  const MecanumKinematics kinematics;
  const MovementMode mode = GetParam();
  const std::optional<Twist> twist = twist_for_mode(mode, 0.3);
  ASSERT_TRUE(twist.has_value());
  const std::optional<InverseResult> result = kinematics.inverse(*twist);
  ASSERT_TRUE(result.has_value());
  const std::array<int, 4> expected = table1_signs(mode);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(sign_of(result->speeds.motor_rpm[i]), expected[i])
        << to_string(mode) << " motor " << i + 1 << " rpm " << result->speeds.motor_rpm[i];
  }
}

TEST_P(Table1Row, ModeSpeedsHaveExactSignsAndEqualMagnitudes) {
  const MecanumKinematics kinematics;
  const MovementMode mode = GetParam();
  const std::optional<InverseResult> result = kinematics.motor_rpm_for_mode(mode, 0.2);
  ASSERT_TRUE(result.has_value());
  EXPECT_FALSE(result->scaled);
  const std::array<int, 4> expected = table1_signs(mode);
  double magnitude = -1.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const double rpm = result->speeds.motor_rpm[i];
    if (expected[i] == 0) {
      EXPECT_EQ(rpm, 0.0);
      continue;
    }
    EXPECT_EQ(sign_of(rpm), expected[i]);
    if (magnitude < 0.0) magnitude = std::abs(rpm);
    EXPECT_NEAR(std::abs(rpm), magnitude, 1e-9);
  }
}

TEST_P(Table1Row, RoundTripRecoversModeTwist) {
  const MecanumKinematics kinematics;
  const std::optional<Twist> twist = twist_for_mode(GetParam(), 0.25);
  ASSERT_TRUE(twist.has_value());
  const std::optional<Twist> back = kinematics.forward(kinematics.inverse(*twist)->speeds);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR(back->vx_mps, twist->vx_mps, 1e-12);
  EXPECT_NEAR(back->vy_mps, twist->vy_mps, 1e-12);
  EXPECT_NEAR(back->wz_radps, twist->wz_radps, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(AllModes, Table1Row, ::testing::ValuesIn(kAllMovementModes),
                         [](const ::testing::TestParamInfo<MovementMode>& info) {
                           return std::string(to_string(info.param));
                         });

TEST(MecanumKinematics, ForwardSpeedMatchesWheelGeometry) {
  const MecanumParams params;
  const MecanumKinematics kinematics(params);
  const double speed_mps = 0.5;
  const auto result = kinematics.inverse(Twist{speed_mps, 0.0, 0.0});
  ASSERT_TRUE(result.has_value());
  const double wheel_rpm = speed_mps / (std::numbers::pi * params.wheel_diameter_m) * 60.0;
  for (double rpm : result->speeds.motor_rpm) EXPECT_NEAR(rpm, wheel_rpm * params.gear_ratio, 1e-9);
}

TEST(MecanumKinematics, ClockwiseIsNegativeYawRate) {
  const auto twist = twist_for_mode(MovementMode::kClockwise, 0.2);
  ASSERT_TRUE(twist.has_value());
  EXPECT_LT(twist->wz_radps, 0.0);
  const MecanumKinematics kinematics;
  const auto back =
      kinematics.forward(kinematics.motor_rpm_for_mode(MovementMode::kClockwise, 0.2)->speeds);
  ASSERT_TRUE(back.has_value());
  EXPECT_LT(back->wz_radps, 0.0);
}

TEST(MecanumKinematics, RoundTripOfArbitraryTwists) {
  const MecanumKinematics kinematics;
  for (const Twist& twist :
       {Twist{0.1, -0.2, 0.3}, Twist{-0.4, 0.05, -0.7}, Twist{0.0, 0.33, 0.0}}) {
    const auto result = kinematics.inverse(twist);
    ASSERT_TRUE(result.has_value());
    ASSERT_FALSE(result->scaled);
    const auto back = kinematics.forward(result->speeds);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR(back->vx_mps, twist.vx_mps, 1e-12);
    EXPECT_NEAR(back->vy_mps, twist.vy_mps, 1e-12);
    EXPECT_NEAR(back->wz_radps, twist.wz_radps, 1e-12);
  }
}

TEST(MecanumKinematics, ScalingKeepsDirectionAndRespectsLimit) {
  const MecanumParams params;
  const MecanumKinematics kinematics(params);
  const Twist fast{3.0, 1.5, 2.0};  // far beyond 2000 rpm on every wheel
  const auto result = kinematics.inverse(fast);
  ASSERT_TRUE(result.has_value());
  EXPECT_TRUE(result->scaled);
  EXPECT_GT(result->scale_factor, 0.0);
  EXPECT_LT(result->scale_factor, 1.0);
  double peak = 0.0;
  for (double rpm : result->speeds.motor_rpm) peak = std::max(peak, std::abs(rpm));
  EXPECT_NEAR(peak, params.max_motor_rpm, 1e-9);

  const auto achieved = kinematics.forward(result->speeds);
  ASSERT_TRUE(achieved.has_value());
  EXPECT_NEAR(achieved->vx_mps, fast.vx_mps * result->scale_factor, 1e-9);
  EXPECT_NEAR(achieved->vy_mps, fast.vy_mps * result->scale_factor, 1e-9);
  EXPECT_NEAR(achieved->wz_radps, fast.wz_radps * result->scale_factor, 1e-9);
}

TEST(MecanumKinematics, SpeedsAtTheLimitAreNotScaled) {
  const MecanumParams params;
  const MecanumKinematics kinematics(params);
  // A straight run exactly at the motor limit.
  const double limit_mps =
      params.max_motor_rpm / params.gear_ratio / 60.0 * std::numbers::pi * params.wheel_diameter_m;
  const auto result = kinematics.inverse(Twist{limit_mps * (1.0 - 1e-12), 0.0, 0.0});
  ASSERT_TRUE(result.has_value());
  EXPECT_FALSE(result->scaled);
  EXPECT_EQ(result->scale_factor, 1.0);
}

TEST(MecanumKinematics, ZeroStaysZero) {
  const MecanumKinematics kinematics;
  const auto result = kinematics.inverse(Twist{});
  ASSERT_TRUE(result.has_value());
  EXPECT_FALSE(result->scaled);
  for (double rpm : result->speeds.motor_rpm) {
    EXPECT_EQ(rpm, 0.0);
    EXPECT_FALSE(std::signbit(rpm));
  }
  const auto back = kinematics.forward(WheelSpeeds{});
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->vx_mps, 0.0);
  EXPECT_EQ(back->vy_mps, 0.0);
  EXPECT_EQ(back->wz_radps, 0.0);
  const auto stop = kinematics.motor_rpm_for_mode(MovementMode::kStop, 0.5);
  ASSERT_TRUE(stop.has_value());
  for (double rpm : stop->speeds.motor_rpm) EXPECT_EQ(rpm, 0.0);
}

TEST(MecanumKinematics, NonFiniteInputIsRejected) {
  const MecanumKinematics kinematics;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(kinematics.inverse(Twist{nan, 0.0, 0.0}).has_value());
  EXPECT_FALSE(kinematics.inverse(Twist{0.0, inf, 0.0}).has_value());
  EXPECT_FALSE(kinematics.inverse(Twist{0.0, 0.0, -inf}).has_value());
  EXPECT_FALSE(kinematics.forward(WheelSpeeds{{0.0, nan, 0.0, 0.0}}).has_value());
  EXPECT_FALSE(kinematics.forward(WheelSpeeds{{0.0, 0.0, 0.0, inf}}).has_value());
  EXPECT_FALSE(kinematics.motor_rpm_for_mode(MovementMode::kForward, nan).has_value());
  EXPECT_FALSE(kinematics.motor_rpm_for_mode(MovementMode::kForward, inf).has_value());
  EXPECT_FALSE(kinematics.motor_rpm_for_mode(MovementMode::kForward, -0.1).has_value());
}

TEST(MecanumKinematics, InvalidParamsThrowWithFieldName) {
  MecanumParams params;
  params.wheel_diameter_m = 0.0;
  try {
    MecanumKinematics kinematics(params);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("wheel_diameter_m"), std::string::npos);
  }
  params = {};
  params.gear_ratio = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(MecanumKinematics{params}, std::invalid_argument);
  params = {};
  params.max_motor_rpm = -1.0;
  EXPECT_THROW(MecanumKinematics{params}, std::invalid_argument);
}

TEST(Odometry, StraightLine) {
  Odometry odometry;
  ASSERT_TRUE(odometry.integrate(Twist{0.2, 0.0, 0.0}, 2.0));
  EXPECT_NEAR(odometry.pose().x_m, 0.4, 1e-12);
  EXPECT_NEAR(odometry.pose().y_m, 0.0, 1e-12);
  EXPECT_NEAR(odometry.pose().theta_rad, 0.0, 1e-12);
}

TEST(Odometry, SidewaysMotionFollowsHeading) {
  Odometry odometry(Pose2d{1.0, 1.0, std::numbers::pi / 2.0});
  ASSERT_TRUE(odometry.integrate(Twist{0.0, 0.5, 0.0}, 1.0));  // left of a robot facing +y is -x
  EXPECT_NEAR(odometry.pose().x_m, 0.5, 1e-12);
  EXPECT_NEAR(odometry.pose().y_m, 1.0, 1e-12);
}

TEST(Odometry, FullCircleReturnsToStart) {
  Odometry odometry;
  const double wz = 0.5;
  const double period_s = 2.0 * std::numbers::pi / wz;
  ASSERT_TRUE(odometry.integrate(Twist{0.3, 0.0, wz}, period_s));
  EXPECT_NEAR(odometry.pose().x_m, 0.0, 1e-9);
  EXPECT_NEAR(odometry.pose().y_m, 0.0, 1e-9);
  EXPECT_NEAR(std::abs(std::remainder(odometry.pose().theta_rad, 2 * std::numbers::pi)), 0.0, 1e-9);
}

TEST(Odometry, ArcIsIndependentOfStepCount) {
  const Twist twist{0.3, -0.1, 0.4};
  Odometry one_step;
  ASSERT_TRUE(one_step.integrate(twist, 3.0));
  Odometry many_steps;
  for (int i = 0; i < 300; ++i) ASSERT_TRUE(many_steps.integrate(twist, 0.01));
  EXPECT_NEAR(one_step.pose().x_m, many_steps.pose().x_m, 1e-9);
  EXPECT_NEAR(one_step.pose().y_m, many_steps.pose().y_m, 1e-9);
  EXPECT_NEAR(one_step.pose().theta_rad, many_steps.pose().theta_rad, 1e-9);
  // Quarter turn to the left while driving forward ends up ahead and to the left.
  Odometry quarter;
  ASSERT_TRUE(quarter.integrate(Twist{1.0, 0.0, std::numbers::pi / 2.0}, 1.0));
  EXPECT_NEAR(quarter.pose().x_m, 2.0 / std::numbers::pi, 1e-12);
  EXPECT_NEAR(quarter.pose().y_m, 2.0 / std::numbers::pi, 1e-12);
  EXPECT_NEAR(quarter.pose().theta_rad, std::numbers::pi / 2.0, 1e-12);
}

TEST(Odometry, RejectsBadInputWithoutMoving) {
  Odometry odometry(Pose2d{1.0, 2.0, 0.5});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(odometry.integrate(Twist{nan, 0.0, 0.0}, 0.1));
  EXPECT_FALSE(odometry.integrate(Twist{0.1, 0.0, 0.0}, -0.1));
  EXPECT_FALSE(odometry.integrate(Twist{0.1, 0.0, 0.0}, std::numeric_limits<double>::infinity()));
  EXPECT_EQ(odometry.pose().x_m, 1.0);
  EXPECT_EQ(odometry.pose().y_m, 2.0);
  EXPECT_EQ(odometry.pose().theta_rad, 0.5);
}

TEST(Odometry, ThetaStaysWrapped) {
  Odometry odometry;
  ASSERT_TRUE(odometry.integrate(Twist{0.0, 0.0, 1.0}, 10.0));
  EXPECT_GT(odometry.pose().theta_rad, -std::numbers::pi);
  EXPECT_LE(odometry.pose().theta_rad, std::numbers::pi);
  EXPECT_NEAR(odometry.pose().theta_rad, std::remainder(10.0, 2 * std::numbers::pi), 1e-12);
}

}  // namespace
}  // namespace relay::mecanum
