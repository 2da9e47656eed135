// The Localizer's matching rules against counts and residuals known in closed form: when
// neighbours are searched again (every iteration with reuse, or IKFoM's after-convergence rule)
// and the residual gates (absolute, Fast-LIO2's range-scaled).
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <vector>

#include "limo/localizer.hpp"
#include "limo/so3.hpp"
#include "synthetic.hpp"

namespace {

using Eigen::Vector3d;
using limo::State;

/// Map points on the horizontal patch [x0, x1] x [y0, y1] at height z, every 0.2 m.
void add_patch(std::vector<Vector3d>& pts, double x0, double x1, double y0, double y1, double z) {
  for (double x = x0; x <= x1; x += 0.2)
    for (double y = y0; y <= y1; y += 0.2) pts.emplace_back(x, y, z);
}

/// A box-shaped room: ground [-12, 12] x [-10, 10] and four walls 4 m high, every 0.2 m.
std::vector<Vector3d> room_points() {
  std::vector<Vector3d> room;
  add_patch(room, -12, 12, -10, 10, 0.0);
  for (double a = -12; a <= 12; a += 0.2) {
    for (double z = 0.2; z <= 4.0; z += 0.2) {
      room.emplace_back(a, -10, z);
      room.emplace_back(a, 10, z);
      if (std::abs(a) <= 10) {
        room.emplace_back(-12, a, z);
        room.emplace_back(12, a, z);
      }
    }
  }
  return room;
}

/// 600 rays (8 elevations from -0.25 rad) from p in the same room, open above (the scan
/// never reaches 4 m); LiDAR = IMU frame, world-aligned.
std::vector<Vector3d> room_scan(const Vector3d& p) {
  limo::synthetic::Scene scene;
  scene.room = Eigen::AlignedBox3d(Vector3d(-12, -10, 0), Vector3d(12, 10, 1e3));
  std::vector<Vector3d> scan;
  for (int i = 0; i < 600; ++i) {
    const double az = 2 * M_PI * i / 600.0, el = -0.25 + 0.05 * (i % 8);
    const Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    if (const std::optional<double> t = scene.cast(p, d, 100.0)) scan.push_back(*t * d);
  }
  return scan;
}

TEST(LocalizerRematch, ReusedNeighboursGiveTheSameCorrectionWithFewerSearches) {
  // A box-shaped room (ground and four walls, map points every 0.2 m); a scan from the true
  // pose (1.5 m above the ground, level); the prediction 6 cm and 0.6 deg off, so that the
  // first iteration moves every point by centimetres and the later ones by less. Each
  // iteration searches every point again with rematch_distance 0 (exactly points x
  // iterations); with 2 cm only the points that moved that far, and the corrections agree.
  limo::Mapper map(limo::MapperParams{});
  map.add(room_points(), Vector3d::Zero());
  const Vector3d p_true(1.0, -0.5, 1.5);
  const std::vector<Vector3d> scan = room_scan(p_true);
  State predicted;
  predicted.p_world_imu = p_true + Vector3d(0.04, -0.03, 0.03);
  predicted.q_world_imu = Eigen::Quaterniond(limo::so3::exp(Vector3d(0.004, -0.006, 0.008)));
  const auto correct = [&](double rematch) {
    limo::LocalizerParams lp;
    lp.estimate_extrinsics = false;
    lp.rematch_distance = rematch;
    lp.convergence = 1e-6;
    lp.max_iterations = 6;
    limo::Localizer loc(lp);
    limo::Covariance P = loc.initial_covariance();
    P.block<6, 6>(0, 0) = 1e-2 * Eigen::Matrix<double, 6, 6>::Identity();
    loc.reset(predicted, P);
    const limo::LocalizerResult r = loc.update(scan, map);
    EXPECT_TRUE(r.updated);
    return std::pair<limo::LocalizerResult, State>(r, loc.state());
  };
  const auto [every, x_every] = correct(0.0);
  const auto [reuse, x_reuse] = correct(0.02);
  const auto [once, x_once] = correct(1e9);
  ASSERT_GE(every.iterations, 3);
  EXPECT_EQ(every.neighbour_searches, every.points * every.iterations);
  EXPECT_EQ(once.neighbour_searches, once.points);    // the first iteration's search only
  EXPECT_GT(reuse.neighbour_searches, reuse.points);  // the big first step moved them
  EXPECT_LT(reuse.neighbour_searches, reuse.points * reuse.iterations);
  std::printf("searches: %d every iteration (%d iterations), %d with 2 cm (%d), %d once (%d)\n",
              every.neighbour_searches, every.iterations, reuse.neighbour_searches,
              reuse.iterations, once.neighbour_searches, once.iterations);
  for (const State* x : {&x_every, &x_reuse}) {
    EXPECT_LT((x->p_world_imu - p_true).norm(), 1e-3);
    EXPECT_LT(Eigen::AngleAxisd(x->q_world_imu).angle(), 1e-4);
  }
  EXPECT_LT((x_reuse.p_world_imu - x_every.p_world_imu).norm(), 1e-4);
}

TEST(LocalizerRematch, AfterConvergenceSearchesFirstAndAfterEachConvergedStep) {
  // Fast-LIO2's rule on the room of the test above. From the truth, the first step is already
  // below the threshold: search, converge, search again, converge, stop (2 x points). From an
  // offset prediction that never meets a 1e-12 threshold, 4 iterations: the first searches,
  // the second and third reuse, and the last searches once more because none converged.
  limo::Mapper map(limo::MapperParams{});
  map.add(room_points(), Vector3d::Zero());
  const Vector3d p_true(1.0, -0.5, 1.5);
  const std::vector<Vector3d> scan = room_scan(p_true);
  const auto correct = [&](const Vector3d& offset, double convergence) {
    limo::LocalizerParams lp;
    lp.estimate_extrinsics = false;
    lp.rematch = limo::Rematch::kAfterConvergence;
    lp.convergence = convergence;
    lp.max_iterations = 4;
    limo::Localizer loc(lp);
    limo::Covariance P = loc.initial_covariance();
    P.block<6, 6>(0, 0) = 1e-2 * Eigen::Matrix<double, 6, 6>::Identity();
    State x;
    x.p_world_imu = p_true + offset;
    loc.reset(x, P);
    return loc.update(scan, map);
  };
  const limo::LocalizerResult at_truth = correct(Vector3d::Zero(), 1e-3);
  EXPECT_TRUE(at_truth.converged);
  EXPECT_EQ(at_truth.iterations, 2);
  EXPECT_EQ(at_truth.neighbour_searches, 2 * at_truth.points);
  const limo::LocalizerResult never = correct(Vector3d(0.05, -0.04, 0.03), 1e-12);
  EXPECT_FALSE(never.converged);
  EXPECT_EQ(never.iterations, 4);
  EXPECT_EQ(never.neighbour_searches, 2 * never.points);
}

TEST(LocalizerGate, RangeScaledGateKeepsResidualsBelowSqrtRangeOverNine) {
  // Ground points seen from 1.5 m up, raised by delta above the mapped ground: their residual
  // is delta. Fast-LIO2's gate keeps |delta| < sqrt(range) / 9: at 3 m ahead (range 3.35 m,
  // limit 0.203 m) 0.1 m passes and 0.3 m does not; at 16 m (range 16.07 m, limit 0.445 m)
  // 0.3 m passes and 0.6 m does not. The absolute gate (max_residual 1 m) keeps all four.
  limo::Mapper map(limo::MapperParams{});
  std::vector<Vector3d> ground;
  add_patch(ground, -2, 20, -6, 6, 0.0);
  map.add(ground, Vector3d::Zero());
  std::vector<Vector3d> scan;  // LiDAR = IMU frame at (0, 0, 1.5), level
  for (const auto& [d, delta] :
       std::vector<std::pair<double, double>>{{3.0, 0.1}, {3.0, 0.3}, {16.0, 0.3}, {16.0, 0.6}}) {
    for (int i = 0; i < 20; ++i) scan.emplace_back(d, -3.0 + 0.3 * i, -1.5 + delta);
  }
  const auto matches = [&](limo::ResidualGate gate) {
    limo::LocalizerParams lp;
    lp.estimate_extrinsics = false;
    lp.residual_gate = gate;
    lp.max_iterations = 1;
    limo::Localizer loc(lp);
    State x;
    x.p_world_imu = Vector3d(0, 0, 1.5);
    loc.reset(x, loc.initial_covariance());
    return loc.update(scan, map).matches;
  };
  EXPECT_EQ(matches(limo::ResidualGate::kRangeScaled), 40);
  EXPECT_EQ(matches(limo::ResidualGate::kAbsolute), 80);
}

}  // namespace
