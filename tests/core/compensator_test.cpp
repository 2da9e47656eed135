// Compensator: a sweep taken on a known aggressive trajectory (20 m/s, 500 deg/s) is
// deskewed with IMU integration and compared with the true static scene.
#include "limo/compensator.hpp"

#include <gtest/gtest.h>

#include "limo/kinematics.hpp"
#include "limo/so3.hpp"
#include "synthetic.hpp"

namespace {

using namespace limo::synthetic;
using Eigen::Vector3d;

struct Motion {
  const char* name;
  double speed;     // m/s
  double yaw_rate;  // rad/s
  double weave;     // m, lateral sinusoid amplitude (adds acceleration)
};

Trajectory moving(const Motion& m) {
  return Trajectory{[=](Jet t, Jet p[3], Jet e[3]) {
    p[0] = Jet(m.speed) * t;
    p[1] = Jet(m.weave) * sin(Jet(6.0) * t);
    p[2] = Jet(1.0) + Jet(0.1) * sin(Jet(4.0) * t);
    e[0] = Jet(0.05) * sin(Jet(3.0) * t);
    e[1] = Jet(0.03) * cos(Jet(5.0) * t);
    e[2] = Jet(m.yaw_rate) * t;
  }};
}

class Deskew : public ::testing::TestWithParam<Motion> {};

TEST_P(Deskew, RecoversTheStaticSceneToAMillimetre) {
  const Trajectory traj = moving(GetParam());
  const Scene scene = racing_scene();
  const SpinningLidar lidar;
  Eigen::Isometry3d T_il = Eigen::Isometry3d::Identity();
  T_il.linear() = limo::so3::exp(Vector3d(0.01, 0.02, 0.5));
  T_il.translation() = Vector3d(0.4, -0.1, 0.6);
  const double t0 = 0.3, t1 = 0.4;  // one full rotation
  const std::vector<limo::Point> pts = lidar.scan(scene, traj, T_il, t0, t1);
  ASSERT_GT(pts.size(), 5000u);
  const std::vector<limo::ImuSample> imu = imu_stream(traj, 0.0, 1.0, 1000.0);
  // The only state given is the true one at the sweep start.
  const limo::State x0 = true_state(traj, t0, T_il);
  const std::vector<limo::State> states{x0};
  const limo::Compensator comp;
  const std::vector<Vector3d> out = comp.deskew(pts, states, imu, t1);
  ASSERT_EQ(out.size(), pts.size());
  // Reference: each point's true world position seen from the LiDAR pose at t1.
  const Eigen::Isometry3d T_end_inv = (traj.at(t1).T() * T_il).inverse();
  double max_err = 0, max_skew = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vector3d world = traj.at(pts[i].t).T() * T_il * pts[i].xyz();
    const Vector3d truth = T_end_inv * world;
    max_err = std::max(max_err, (out[i] - truth).norm());
    max_skew = std::max(max_skew, (pts[i].xyz() - truth).norm());
  }
  EXPECT_LT(max_err, 1e-3) << "distortion before deskewing: " << max_skew << " m";
  EXPECT_GT(max_skew, 1.0);  // the sweep really was distorted
  // World-frame version: same points, each through its own pose.
  const std::vector<Vector3d> world = comp.to_world(pts, states, imu);
  double max_world = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    max_world =
        std::max(max_world, (world[i] - traj.at(pts[i].t).T() * T_il * pts[i].xyz()).norm());
  }
  EXPECT_LT(max_world, 1e-3);
}
INSTANTIATE_TEST_SUITE_P(Aggressive, Deskew,
                         ::testing::Values(Motion{"fast_spin", 20.0, 500.0 * M_PI / 180, 0.5},
                                           Motion{"fast_straight", 20.0, 0.0, 1.0},
                                           Motion{"spin_in_place", 0.0, 500.0 * M_PI / 180, 0.0}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Deskew, LaterStatesOverrideIntegration) {
  // Two states: integration restarts at the second, so a wrong velocity there shows.
  limo::State a, b;
  a.t = 0.0;
  b.t = 0.05;
  b.p_world_imu = Vector3d(1.0, 0, 0);
  b.v_world = Vector3d(0, 0, 0);
  std::vector<limo::ImuSample> imu(2);
  imu[0].t = 0.0;
  imu[1].t = 1.0;
  imu[0].acc = imu[1].acc = Vector3d(0, 0, 9.81);
  const limo::Compensator comp;
  const std::vector<limo::State> states{a, b};
  EXPECT_NEAR(comp.pose_at(0.02, states, imu).translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(comp.pose_at(0.07, states, imu).translation().x(), 1.0, 1e-12);
}

}  // namespace

TEST(Deskew, PoseAtAnyTimeIsTheStrapdownIntegrationToIt) {
  // pose_at() evaluates the strapdown step for the pose only; integrate_through() (the
  // Localizer's propagation) integrates the whole state up to t: both must agree.
  const Trajectory traj = moving(Motion{"fast_spin", 20.0, 500.0 * M_PI / 180, 0.5});
  const std::vector<limo::ImuSample> imu = imu_stream(traj, 0.0, 1.0, 400.0);
  limo::State x0 = true_state(traj, 0.2, Eigen::Isometry3d::Identity());
  x0.bias_gyr = Vector3d(0.01, -0.02, 0.03);
  x0.bias_acc = Vector3d(-0.1, 0.2, 0.05);
  const limo::Compensator comp;
  const std::vector<limo::State> states{x0};
  for (double t = 0.2; t < 0.3; t += 0.00137) {
    const std::vector<limo::State> steps = limo::integrate_through(x0, imu, t);
    const limo::State& ref = steps.empty() ? x0 : steps.back();
    const Eigen::Isometry3d T = comp.pose_at(t, states, imu);
    EXPECT_LT((T.translation() - ref.p_world_imu).norm(), 1e-9) << "t = " << t;
    EXPECT_LT((T.linear() - ref.q_world_imu.toRotationMatrix()).norm(), 1e-9) << "t = " << t;
  }
}

TEST(Deskew, EachPointIsPlacedByThePoseAtItsOwnTime) {
  // deskew()/to_world() expand the motion about a pose shared by the points of ~50 us
  // (a column); against the exact pose of each point's own time, at 20 m/s and 500 deg/s.
  const Trajectory traj = moving(Motion{"fast_spin", 20.0, 500.0 * M_PI / 180, 0.5});
  const Scene scene = racing_scene();
  const SpinningLidar lidar;
  const Eigen::Isometry3d T_il = Eigen::Isometry3d::Identity();
  const std::vector<limo::Point> pts = lidar.scan(scene, traj, T_il, 0.3, 0.4);
  const std::vector<limo::ImuSample> imu = imu_stream(traj, 0.0, 1.0, 400.0);
  const limo::State x0 = true_state(traj, 0.3, T_il);
  const std::vector<limo::State> states{x0};
  const limo::Compensator comp;
  const std::vector<Vector3d> world = comp.to_world(pts, states, imu);
  ASSERT_EQ(world.size(), pts.size());
  double max_err = 0;
  for (std::size_t i = 0; i < pts.size(); i += 7) {
    const Vector3d exact = comp.pose_at(pts[i].t, states, imu) * pts[i].xyz();
    max_err = std::max(max_err, (world[i] - exact).norm());
  }
  EXPECT_LT(max_err, 1e-6);  // m, at ranges up to 100 m (measured: 8e-8)
}

namespace {

TEST_P(Deskew, PointVelocitiesAreTheDerivativeOfTheDeskewInThePointTime) {
  // deskew_with_velocities(): each point's velocity, the time offset's Jacobian column. Against
  // (a) the closed form of the trajectory: d/dt of the LiDAR-fixed point's world position,
  // v + R (w x p_imu), seen in the LiDAR frame at t_end; and (b) central differences of the
  // deskewed points with every stamp moved by +-h.
  const Trajectory traj = moving(GetParam());
  const Scene scene = racing_scene();
  const SpinningLidar lidar;
  Eigen::Isometry3d T_il = Eigen::Isometry3d::Identity();
  T_il.linear() = limo::so3::exp(Vector3d(0.01, 0.02, 0.5));
  T_il.translation() = Vector3d(0.4, -0.1, 0.6);
  const double t0 = 0.3, t1 = 0.32;  // a 20 ms slice
  const std::vector<limo::Point> pts = lidar.scan(scene, traj, T_il, t0, t1);
  ASSERT_GT(pts.size(), 1000u);
  const std::vector<limo::ImuSample> imu = imu_stream(traj, 0.0, 1.0, 1000.0);
  const limo::State x0 = true_state(traj, t0, T_il);
  const std::vector<limo::State> states{x0};
  const limo::Compensator comp;
  const limo::Compensator::Deskewed d = comp.deskew_with_velocities(pts, states, imu, t1);
  ASSERT_EQ(d.points.size(), pts.size());
  ASSERT_EQ(d.velocities.size(), pts.size());
  const std::vector<Vector3d> plain = comp.deskew(pts, states, imu, t1);
  for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(d.points[i], plain[i]);
  const double h = 1e-5;  // s
  std::vector<limo::Point> later = pts, earlier = pts;
  for (limo::Point& p : later) p.t += h;
  for (limo::Point& p : earlier) p.t -= h;
  const std::vector<Vector3d> up = comp.deskew(later, states, imu, t1);
  const std::vector<Vector3d> down = comp.deskew(earlier, states, imu, t1);
  const Eigen::Matrix3d R_end_inv = (traj.at(t1).T() * T_il).linear().transpose();
  double max_closed = 0, max_numeric = 0, max_speed = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const TruthSample g = traj.at(pts[i].t);
    const Vector3d x_imu = T_il * pts[i].xyz();
    const Vector3d closed = R_end_inv * (g.v + g.R * g.w_body.cross(x_imu));
    const Vector3d numeric = (up[i] - down[i]) / (2 * h);
    max_closed = std::max(max_closed, (d.velocities[i] - closed).norm());
    max_numeric = std::max(max_numeric, (d.velocities[i] - numeric).norm());
    max_speed = std::max(max_speed, closed.norm());
  }
  std::printf(
      "[%s] point speeds up to %.1f m/s; velocity error %.2e m/s (closed form), %.2e m/s "
      "(central differences)\n",
      GetParam().name, max_speed, max_closed, max_numeric);
  EXPECT_GT(max_speed, 10.0);
  EXPECT_LT(max_closed, 2e-4 * max_speed);
  EXPECT_LT(max_numeric, 2e-4 * max_speed);
}

}  // namespace
