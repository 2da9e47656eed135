// Umeyama alignment against known transforms (closed form) and Eigen's own implementation.
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "limo/sim/metrics/alignment.hpp"

namespace limo::sim::metrics {
namespace {

/// A non-planar trajectory: a wobbling loop.
Trajectory loop(std::size_t n = 200) {
  Trajectory t;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = 2.0 * M_PI * static_cast<double>(i) / static_cast<double>(n);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() =
        Eigen::AngleAxisd(s + 0.3 * std::sin(3 * s), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(10 * std::cos(s), 6 * std::sin(s), 0.5 * std::sin(2 * s));
    t.push_back(0.1 * static_cast<double>(i), T);
  }
  return t;
}

Similarity known(double scale) {
  Similarity S;
  S.R = (Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  S.t = Eigen::Vector3d(4.0, -2.5, 1.25);
  S.scale = scale;
  return S;
}

struct UmeyamaCase {
  Alignment alignment;
  double scale;
};

class UmeyamaRecovers : public ::testing::TestWithParam<UmeyamaCase> {};

TEST_P(UmeyamaRecovers, KnownTransformFromNoiseFreeTrajectory) {
  const auto [alignment, scale] = GetParam();
  const Trajectory gt = loop();
  // est = S^-1 gt, so aligning est onto gt must find S.
  const Similarity S = known(scale);
  Similarity inverse;
  inverse.R = S.R.transpose();
  inverse.scale = 1.0 / S.scale;
  inverse.t = -inverse.scale * inverse.R * S.t;
  const Trajectory est = transformed(gt, inverse);

  Similarity found;
  const Trajectory aligned = align(gt, est, alignment, &found);
  EXPECT_TRUE(found.R.isApprox(S.R, 1e-12));
  EXPECT_TRUE(found.t.isApprox(S.t, 1e-12));
  EXPECT_NEAR(found.scale, S.scale, 1e-12);
  for (std::size_t i = 0; i < gt.size(); ++i)
    EXPECT_TRUE(aligned.poses[i].matrix().isApprox(gt.poses[i].matrix(), 1e-10));
}

INSTANTIATE_TEST_SUITE_P(Alignment, UmeyamaRecovers,
                         ::testing::Values(UmeyamaCase{Alignment::kSE3, 1.0},
                                           UmeyamaCase{Alignment::kSim3, 1.0},
                                           UmeyamaCase{Alignment::kSim3, 0.37},
                                           UmeyamaCase{Alignment::kSim3, 2.5}));

TEST(Umeyama, AgreesWithEigenOnNoisyPoints) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  const Similarity S = known(1.7);
  Eigen::Matrix3Xd src(3, 100), tgt(3, 100);
  for (int i = 0; i < 100; ++i) {
    src.col(i) = Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 20.0;
    tgt.col(i) =
        S.scale * S.R * src.col(i) + S.t + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  }
  for (const bool with_scale : {false, true}) {
    const Similarity ours = umeyama(src, tgt, with_scale);
    const Eigen::Matrix4d eigen = Eigen::umeyama(src, tgt, with_scale);
    EXPECT_TRUE((ours.scale * ours.R).isApprox(eigen.topLeftCorner<3, 3>(), 1e-10));
    EXPECT_TRUE(ours.t.isApprox(eigen.topRightCorner<3, 1>(), 1e-10));
  }
}

TEST(Umeyama, NeverReturnsAReflection) {
  // Target = mirror image of the source: the best rotation, not the mirror, must come out.
  Eigen::Matrix3Xd src(3, 4), tgt(3, 4);
  src << 0, 1, 0, 0,  //
      0, 0, 1, 0,     //
      0, 0, 0, 1;
  tgt = src;
  tgt.row(2) *= -1.0;
  const Similarity S = umeyama(src, tgt, false);
  EXPECT_NEAR(S.R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((S.R * S.R.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
}

TEST(Umeyama, RejectsDegenerateInput) {
  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(i, 2.0 * i, 0);
  EXPECT_THROW(umeyama(line, line, false), std::invalid_argument);
  EXPECT_THROW(metrics::umeyama(Eigen::Matrix3Xd(line.leftCols(2)),
                                Eigen::Matrix3Xd(line.leftCols(2)), false),
               std::invalid_argument);
}

TEST(AlignOrigin, PutsTheFirstPoseOnTheGroundTruths) {
  const Trajectory gt = loop();
  const Trajectory est = transformed(gt, known(1.0));
  const Trajectory aligned = align(gt, est, Alignment::kOrigin);
  for (std::size_t i = 0; i < gt.size(); ++i)
    EXPECT_TRUE(aligned.poses[i].matrix().isApprox(gt.poses[i].matrix(), 1e-10));
}

TEST(AlignmentNames, ParseAndPrint) {
  for (const Alignment a :
       {Alignment::kNone, Alignment::kSE3, Alignment::kSim3, Alignment::kOrigin})
    EXPECT_EQ(parse_alignment(to_string(a)), a);
  EXPECT_THROW(parse_alignment("SE3"), std::invalid_argument);
}

}  // namespace
}  // namespace limo::sim::metrics
