// Interpolation, the thesis' incremental error, KITTI drift, RPE over time, statistics and the
// unaligned end errors, each against a closed-form value.
#include <cmath>
#include <functional>
#include <limits>

#include <gtest/gtest.h>

#include "limo/sim/metrics/alignment.hpp"
#include "limo/sim/metrics/evaluation.hpp"
#include "limo/sim/metrics/incremental_error.hpp"
#include "limo/sim/metrics/kitti_drift.hpp"
#include "limo/sim/metrics/pose_error.hpp"
#include "limo/sim/metrics/statistics.hpp"

namespace limo::sim::metrics {
namespace {

Eigen::Matrix3d rot_z(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Eigen::Isometry3d pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

/// Driving forward at v with yaw rate w from the origin: T(t) = Exp(t [v 0 0 0 0 w]).
Eigen::Isometry3d arc(double v, double w, double t) {
  return pose(rot_z(w * t),
              Eigen::Vector3d(v / w * std::sin(w * t), v / w * (1 - std::cos(w * t)), 0));
}

TEST(Interpolation, FollowsTheScrewMotionExactly) {
  const double v = 5.0, w = 1.2;
  Trajectory t;
  t.push_back(0.0, arc(v, w, 0.0));
  t.push_back(1.0, arc(v, w, 1.0));
  for (const double s : {0.0, 0.1, 0.3, 0.5, 0.77, 1.0})
    EXPECT_TRUE(pose_at(t, s).matrix().isApprox(arc(v, w, s).matrix(), 1e-12)) << s;
  EXPECT_THROW(pose_at(t, 1.01), std::out_of_range);
  EXPECT_THROW(pose_at(t, -0.01), std::out_of_range);
}

TEST(Interpolation, LogAndExpAreInverse) {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.3, -1.0, 2.0, 0.4, -0.2, 0.9;
  EXPECT_TRUE(se3_log(se3_exp(xi)).isApprox(xi, 1e-12));
  xi.tail<3>() *= 1e-9;  // near-zero rotation branch
  EXPECT_TRUE(se3_log(se3_exp(xi)).isApprox(xi, 1e-12));
}

// ---- Motion profiles: planar paths, heading along the path, sampled at 100 Hz. ----

struct Profile {
  const char* name;
  std::function<Eigen::Isometry3d(double)> at;  ///< pose at time t
  double duration_s;
};

void PrintTo(const Profile& p, std::ostream* os) {
  *os << p.name;
}

Trajectory sample(const Profile& p, double rate_hz = 100.0) {
  Trajectory t;
  const int n = static_cast<int>(std::round(p.duration_s * rate_hz));
  for (int i = 0; i <= n; ++i) t.push_back(i / rate_hz, p.at(i / rate_hz));
  return t;
}

Eigen::Isometry3d figure_eight(double t) {
  // Lemniscate-like path x = 20 sin(a), y = 10 sin(2a), heading along the tangent.
  const double a = 0.3 * t;
  const Eigen::Vector3d p(20 * std::sin(a), 10 * std::sin(2 * a), 0);
  const double heading = std::atan2(20 * std::cos(2 * a), 20 * std::cos(a));
  return pose(rot_z(heading), p);
}

const Profile kProfiles[] = {
    {"straight",
     [](double t) { return pose(rot_z(0.3), rot_z(0.3) * Eigen::Vector3d(8 * t, 0, 0)); }, 20},
    {"circle", [](double t) { return arc(10.0, 0.5, t); }, 30},
    {"figure_eight", figure_eight, 40},
};

class IncrementalErrorProfiles : public ::testing::TestWithParam<Profile> {};

TEST_P(IncrementalErrorProfiles, ZeroForIdenticalTrajectories) {
  const Trajectory gt = sample(GetParam());
  const IncrementalError e = incremental_error(gt, gt);
  EXPECT_EQ(e.error_sum_m, 0.0);
  EXPECT_EQ(e.relative_pct, 0.0);
  EXPECT_EQ(e.steps, static_cast<std::size_t>(GetParam().duration_s * 10));  // 10 Hz grid
}

TEST_P(IncrementalErrorProfiles, ZeroForARigidlyMovedEstimate) {
  const Trajectory gt = sample(GetParam());
  Similarity S;
  S.R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, -0.3, 1).normalized()).toRotationMatrix();
  S.t = Eigen::Vector3d(100, -50, 3);
  EXPECT_NEAR(incremental_error(gt, transformed(gt, S)).relative_pct, 0.0, 1e-9);
}

TEST_P(IncrementalErrorProfiles, OnePercentForAOnePercentScaleError) {
  // est = 1.01 gt: every increment is 1.01 times the true one, e_t = 0.01 Q^-1 dp_t.
  const Trajectory gt = sample(GetParam());
  Similarity S;
  S.scale = 1.01;
  EXPECT_NEAR(incremental_error(gt, transformed(gt, S)).relative_pct, 1.0, 1e-9);
}

TEST_P(IncrementalErrorProfiles, ConstantHeadingOffset) {
  // Orientation off by psi about the body z axis, positions right: e_t = (Rz(-psi) - I) Q^-1 dp,
  // ‖e_t‖ = 2 sin(psi / 2) ‖dp‖ for planar increments -> 200 sin(psi / 2) %.
  const double psi = 3.0 * M_PI / 180.0;
  const Trajectory gt = sample(GetParam());
  Trajectory est = gt;
  for (Eigen::Isometry3d& T : est.poses) T.linear() = T.linear() * rot_z(psi);
  EXPECT_NEAR(incremental_error(gt, est).relative_pct, 200.0 * std::sin(psi / 2), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Motion, IncrementalErrorProfiles, ::testing::ValuesIn(kProfiles),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(IncrementalError, NanWhenGroundTruthStandsStill) {
  Trajectory still;
  for (int i = 0; i <= 20; ++i) still.push_back(0.1 * i, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(std::isnan(incremental_error(still, still).relative_pct));
}

// ---- KITTI drift on a straight line, 10 Hz, 1 m per frame (exact sums). ----

Trajectory line_1m_per_frame(int frames) {
  Trajectory t;
  for (int i = 0; i < frames; ++i)
    t.push_back(0.1 * i, pose(Eigen::Matrix3d::Identity(), {double(i), 0, 0}));
  return t;
}

TEST(KittiDrift, ScaleErrorGivesItsPercentage) {
  const Trajectory gt = line_1m_per_frame(200);
  Similarity S;
  S.scale = 1.01;
  const KittiDrift d = kitti_drift(gt, transformed(gt, S));
  // Segments with first = 0, 10, ... and first + L <= 199, for L = 10..80: 19+18+...+12.
  EXPECT_EQ(d.segments, 124u);
  EXPECT_NEAR(d.trans_pct, 1.0, 1e-12);
  EXPECT_NEAR(d.rot_deg_per_m, 0.0, 1e-12);
}

TEST(KittiDrift, HeadingDriftPerMetre) {
  // Estimated heading drifts by k rad per metre driven: angle(E) = k L on every segment.
  const double k = 0.002;
  const Trajectory gt = line_1m_per_frame(150);
  Trajectory est = gt;
  for (std::size_t i = 0; i < est.size(); ++i) est.poses[i].linear() = rot_z(k * double(i));
  const KittiDrift d = kitti_drift(gt, est);
  EXPECT_NEAR(d.rot_deg_per_m, k * 180.0 / M_PI, 1e-12);
}

TEST(KittiDrift, NoSegmentsOnAShortTrajectory) {
  const Trajectory gt = line_1m_per_frame(9);
  const KittiDrift d = kitti_drift(gt, gt);
  EXPECT_EQ(d.segments, 0u);
  EXPECT_TRUE(std::isnan(d.trans_pct));
}

// ---- APE / RPE with closed-form values. ----

TEST(PoseError, ConstantOffsetAndAlignment) {
  const Trajectory gt = sample(kProfiles[2]);
  Trajectory est = gt;
  for (Eigen::Isometry3d& T : est.poses) T.translation() += Eigen::Vector3d(0.3, 0.4, 0.0);
  const PoseErrors raw = absolute_pose_error(gt, est);
  EXPECT_NEAR(raw.trans.rmse, 0.5, 1e-12);
  EXPECT_NEAR(raw.trans.min, 0.5, 1e-12);
  EXPECT_NEAR(raw.rot.max, 0.0, 1e-6);
  EXPECT_NEAR(absolute_pose_error(gt, align(gt, est, Alignment::kSE3)).trans.max, 0.0, 1e-9);
}

TEST(PoseError, RpeOverOneSecondOfAScaledEstimate) {
  // 2 m/s, est = 1.01 gt: every 1 s pair is 0.02 m too long.
  const Profile line{"line",
                     [](double t) {
                       return pose(Eigen::Matrix3d::Identity(), {2 * t, 0, 0});
                     },
                     10};
  const Trajectory gt = sample(line);
  Similarity S;
  S.scale = 1.01;
  RpeConfig config;
  config.unit = DeltaUnit::kSeconds;
  config.delta = 1.0;
  const PoseErrors rpe = relative_pose_error(gt, transformed(gt, S), config);
  EXPECT_EQ(rpe.trans.count, 901u);  // starts at 0 .. 9 s, every 10 ms
  EXPECT_NEAR(rpe.trans.rmse, 0.02, 1e-12);
  EXPECT_NEAR(rpe.trans.max, 0.02, 1e-12);
  EXPECT_NEAR(rpe.rot.max, 0.0, 1e-9);
}

TEST(PoseError, RpeFramePairs) {
  const Trajectory gt = line_1m_per_frame(25);
  RpeConfig config;
  config.delta = 10;
  EXPECT_EQ(relative_pose_error(gt, gt, config).trans.count, 2u);  // (0,10), (10,20)
  config.all_pairs = true;
  EXPECT_EQ(relative_pose_error(gt, gt, config).trans.count, 15u);
  config.delta = 2.5;
  EXPECT_THROW(relative_pose_error(gt, gt, config), std::invalid_argument);
}

TEST(Evaluate, UnalignedEndErrors) {
  // Position error growing 1 cm per second, heading error 0.5 deg per second, over 30 s.
  const Trajectory gt = sample(kProfiles[1], 50.0);
  Trajectory est = gt;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const double t = est.stamps[i];
    est.poses[i].translation() += Eigen::Vector3d(0, 0.01 * t, 0);
    est.poses[i].linear() = rot_z(0.5 * M_PI / 180 * t) * est.poses[i].linear();
  }
  const Evaluation r = evaluate(gt, est);
  EXPECT_EQ(r.matched_poses, gt.size());
  EXPECT_NEAR(r.final_pos_err_m, 0.30, 1e-9);
  EXPECT_NEAR(r.max_pos_err_m, 0.30, 1e-9);
  EXPECT_NEAR(r.max_yaw_err_deg, 15.0, 1e-9);
}

// ---- Statistics. ----

TEST(Statistics, PercentilesLikeNumpy) {
  const std::vector<double> v = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(percentile(v, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 50), 3.0);
  EXPECT_DOUBLE_EQ(percentile(v, 95), 4.8);
  EXPECT_DOUBLE_EQ(percentile(v, 99), 4.96);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 5.0);
  EXPECT_TRUE(std::isnan(percentile({}, 50)));
  EXPECT_THROW(percentile(v, 101), std::invalid_argument);
}

TEST(Statistics, RmsAndErrorStats) {
  EXPECT_DOUBLE_EQ(rms({3, 4}), std::sqrt(12.5));
  const ErrorStats s = error_stats({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_EQ(s.count, 4u);
  EXPECT_TRUE(std::isnan(error_stats({}).rmse));
}

}  // namespace
}  // namespace limo::sim::metrics
