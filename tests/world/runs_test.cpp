// Closed-loop runs with the real physics: a lap of FSG, the acceleration event, the scripted
// spin, and straight-line braking against mu g.
#include <cmath>

#include <gtest/gtest.h>

#include "../common/mujoco_test.hpp"
#include "limo/sim/world/runs.hpp"
#include "limo/sim/world/track_io.hpp"
#include "limo/sim/world/track_layouts.hpp"

namespace limo::sim::world {
namespace {

constexpr double kDeg = M_PI / 180.0;

using RunsTest = test::MujocoTest;  // a MuJoCo warning fails the test

TEST_F(RunsTest, LapOfFsgStaysOnTrack) {
  const RunSummary s = run_standard(
      lap_run(load_track(std::string(LIMO_SOURCE_DIR) + "/scenes/tracks/fssim_FSG.yaml")));
  RecordProperty("lap_time_s", std::to_string(s.lap_time));
  RecordProperty("max_lateral_error_m", std::to_string(s.max_lateral_error));
  std::cout << "FSG lap: " << s.to_string() << "\n";
  EXPECT_TRUE(s.lap_completed);
  EXPECT_LT(s.lap_time, 45.0);
  EXPECT_LT(s.max_lateral_error, 1.0);      // centreline to cones is ~1.5 m
  EXPECT_GT(s.min_boundary_distance, 0.3);  // rear axle centre never beyond a boundary
  EXPECT_FALSE(s.rolled_over);
  EXPECT_LT(s.max_acc, 20.0);
}

TEST_F(RunsTest, AccelerationReaches20MetresPerSecond) {
  const RunSummary s = run_standard(acceleration_run());
  std::cout << "Acceleration: " << s.to_string() << "\n";
  EXPECT_GE(s.peak_speed, 20.0);
  EXPECT_LT(s.max_lateral_error, 0.05);
  EXPECT_GT(s.min_boundary_distance, 1.4);
  EXPECT_LT(s.max_acc, 20.0);
}

TEST_F(RunsTest, ScriptedSpinIsFastAndPhysical) {
  const RunSummary s = run_standard(spin_run());
  std::cout << "Spin: " << s.to_string() << "\n";
  EXPECT_GE(s.peak_speed, 20.0);
  EXPECT_GE(s.peak_yaw_rate_fast, 500.0 * kDeg);  // while moving >= 15 m/s
  EXPECT_FALSE(s.rolled_over);
  EXPECT_LT(s.max_abs_roll, 25.0 * kDeg);
  // No contact-chatter spikes: the spin adds little to the accelerations of the straight.
  EXPECT_LT(s.max_acc, 25.0);
  EXPECT_LT(s.max_acc, 1.5 * s.max_acc_before_manoeuvre);
}

TEST_F(RunsTest, SkidpadFigureOfEightFollowsBothCircles) {
  const Track skidpad = make_skidpad();
  const double length = skidpad.centreline().length();
  double max_err = 0.0;
  const RunSummary s =
      run_standard(lap_run(skidpad), [&](const World& w, const Driver& d, const CarCommand&) {
        if (w.time() > 1.0) max_err = std::max(max_err, std::abs(d.diagnostics().lateral_error));
      });
  std::cout << "Skidpad: " << s.to_string() << ", max |lat err| after 1 s " << max_err << "\n";
  EXPECT_GT(s.distance, length - 25.0);  // stops in the exit lane
  EXPECT_LT(max_err, 1.0);
  EXPECT_FALSE(s.rolled_over);
}

/// Straight-line braking with ABS, no aero, no rolling resistance: deceleration ~ mu g.
class Braking : public RunsTest, public ::testing::WithParamInterface<double> {};

TEST_P(Braking, DecelerationIsMuG) {
  const double mu = GetParam();
  WorldOptions opt;
  opt.scene.ground.mu_default = mu;
  opt.car.drag_area = 0.0;
  opt.car.downforce_area = 0.0;
  opt.car.rolling_resistance = 0.0;
  AccelerationParams layout;
  layout.braking_length = 300.0;
  World world(make_acceleration(layout), opt);
  CarCommand cmd;
  cmd.throttle = 1.0;
  world.set_command(cmd);
  while (world.ground_truth().speed < 14.0 && world.time() < 30.0) world.step();
  cmd.throttle = 0.0;
  cmd.brake = 1.0;
  world.set_command(cmd);
  double t0 = -1, t1 = -1;
  while (world.time() < 60.0) {
    world.step();
    const double v = world.ground_truth().speed;
    if (t0 < 0 && v <= 12.0) t0 = world.time();
    if (v <= 4.0) {
      t1 = world.time();
      break;
    }
  }
  ASSERT_GT(t0, 0);
  ASSERT_GT(t1, t0);
  const double decel = 8.0 / (t1 - t0);
  std::cout << "mu " << mu << ": decel " << decel << " m/s^2 = " << decel / (mu * 9.81)
            << " mu g\n";
  EXPECT_GT(decel, 0.88 * mu * 9.81);
  EXPECT_LE(decel, 1.0 * mu * 9.81);
}

INSTANTIATE_TEST_SUITE_P(Surfaces, Braking, ::testing::Values(0.3, 0.7, 1.3));

/// Reverse gear (backing out of a barrier, crash_recovery.yaml): the same throttle drives the
/// car as far backwards as forwards, without aero or rolling resistance (mirror symmetry of
/// the drive torque), and in a straight line.
TEST_F(RunsTest, ReverseMirrorsForwardDrive) {
  auto drive = [](bool reverse) {
    WorldOptions opt;
    opt.car.drag_area = 0.0;
    opt.car.downforce_area = 0.0;
    opt.car.rolling_resistance = 0.0;
    World world(make_acceleration(AccelerationParams{}), opt);
    while (world.time() < 0.5) world.step();  // settle on the suspension
    const Eigen::Isometry3d start = world.ground_truth().T_world_imu;
    CarCommand cmd;
    cmd.throttle = 0.3;
    cmd.reverse = reverse;
    world.set_command(cmd);
    while (world.time() < 2.5) world.step();
    const Eigen::Isometry3d end = world.ground_truth().T_world_imu;
    const Eigen::Vector3d d =
        start.linear().transpose() * (end.translation() - start.translation());
    const double yaw = std::atan2(end.linear()(1, 0), end.linear()(0, 0)) -
                       std::atan2(start.linear()(1, 0), start.linear()(0, 0));
    return std::pair{d, yaw};
  };
  const auto [forward, yaw_f] = drive(false);
  const auto [backward, yaw_b] = drive(true);
  EXPECT_GT(forward.x(), 5.0);  // 2 s at 0.3 throttle: metres, not centimetres
  EXPECT_NEAR(backward.x(), -forward.x(), 0.03 * forward.x());
  EXPECT_NEAR(backward.y(), 0.0, 0.02 * forward.x());
  EXPECT_NEAR(yaw_b, 0.0, 0.5 * kDeg);
  EXPECT_NEAR(yaw_f, 0.0, 0.5 * kDeg);
}

}  // namespace
}  // namespace limo::sim::world
